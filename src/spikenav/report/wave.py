"""The report's spike-wave player: an inline SVG of one wave and a small script that replays it.

The SVG (from :func:`.figures.plot_wave`) shows every waypoint coloured by its first-spike time
with a colour bar in steps, the start (white circle), the goal (gold star), a metre scale bar
and the read-out path. The script (no library, no network) recolours the waypoints frame by
frame: a waypoint is grey until the wave reaches it, then takes its time's colour; the path
appears when the goal fires. A play button and a time slider drive it; without scripts the
page shows the final frame.
"""

from __future__ import annotations

import html
import json

import numpy as np

from spikenav.report.figures import GREY, plot_wave, svg_text, wave_colors
from spikenav.report.html import Report, unique_svg_ids

SCRIPT = r"""
(function(){
  document.querySelectorAll("figure.wave").forEach(function(fig){
    var times=JSON.parse(fig.getAttribute("data-times")), colors=JSON.parse(fig.getAttribute("data-colors"));
    var grey=fig.getAttribute("data-grey"), tEnd=parseInt(fig.getAttribute("data-tend"),10);
    var nodes=fig.querySelectorAll('[id$="wave-nodes"] use'), path=fig.querySelector('[id$="wave-path"]');
    var slider=fig.querySelector("input[type=range]"), label=fig.querySelector(".wave-time"), button=fig.querySelector("button");
    var timer=null;
    function show(t){
      for(var i=0;i<nodes.length;i++){nodes[i].style.fill=(times[i]>=0&&times[i]<=t)?colors[i]:grey;}
      if(path){path.style.visibility=t>=tEnd?"visible":"hidden";}
      slider.value=t; label.textContent="t = "+t+" of "+tEnd+" steps"; fig.setAttribute("data-shown",t);
    }
    function stop(){if(timer){clearInterval(timer);timer=null;}button.textContent="Play";}
    button.addEventListener("click",function(){
      if(timer){stop();return;}
      var t=parseInt(slider.value,10); if(t>=tEnd)t=-1;
      button.textContent="Pause";
      timer=setInterval(function(){t+=1;show(t);if(t>=tEnd)stop();},Math.max(40,Math.min(250,4000/Math.max(tEnd,1))));
    });
    slider.addEventListener("input",function(){stop();show(parseInt(slider.value,10));});
    show(tEnd);
  });
})();
"""


def _hex(rgba) -> str:
    r, g, b = (int(round(255 * float(v))) for v in rgba[:3])
    return f"#{r:02x}{g:02x}{b:02x}"


def add_wave(report: Report, graph, first_spike_times, path, caption: str, title: str | None = None) -> Report:
    """Add the wave player for one plan (first-spike times, -1 = never fired) to ``report``."""
    t = np.asarray(first_spike_times, dtype=np.int64)
    colors, t_end = wave_colors(t)
    k = report.next_figure_id()
    raw = svg_text(plot_wave(graph, t, path, title=title, node_gid="wave-nodes", path_gid="wave-path"))
    report.save_svg(raw, caption)
    svg = unique_svg_ids(raw, f"f{k}-")
    import matplotlib.colors as mcolors

    attrs = {
        "data-times": json.dumps(t.tolist()),
        "data-colors": json.dumps([_hex(c) for c in colors]),
        "data-grey": _hex(mcolors.to_rgba(GREY)),
        "data-tend": str(t_end),
    }
    attr = " ".join(f'{a}="{html.escape(v, quote=True)}"' for a, v in attrs.items())
    markup = (
        f'<figure class="wave" id="fig-{k}" {attr}>'
        + svg.replace("<svg ", '<svg role="img" aria-label="spike wave" ', 1)
        + '<div class="wave-controls"><button type="button">Play</button>'
        f'<input type="range" min="0" max="{t_end}" value="{t_end}" step="1" aria-label="time step">'
        f'<span class="wave-time">t = {t_end} of {t_end} steps</span></div>'
        f"<figcaption>{html.escape(caption)}</figcaption></figure>"
    )
    return report.add_raw(markup, "wave", SCRIPT)
