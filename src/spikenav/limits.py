"""Bounds on sizes a user asks for: past these a run would take weeks, so it is refused at once.

Kept in one light module so the command-line parsers can check arguments before any heavy
import or any work starts.
"""

#: Most trials one training run accepts (the paper ran 350; a million is weeks of simulated driving).
MAX_TRIALS = 1_000_000
#: Most routes one Table I run drives (the paper drove 25 per planner).
MAX_ROUTES = 10_000
#: Largest delay resolution k in ``delay = round(k * cost)``: delays up to 10 000 steps keep
#: every wave short, and a finer resolution changes no route on a 1..10 map (ties aside).
MAX_DELAY_RESOLUTION = 1000
#: Most terrain samples a MuJoCo heightfield may have: MuJoCo keeps float32 data plus its own
#: copies (about 40 bytes a sample with ours); 25 million samples is ~1 GiB, a tenth of a
#: shared 24 GiB machine's share, and 400x the park's 62 500 at 0.5 m.
MAX_HFIELD_CELLS = 25_000_000
