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
#: Most terrain samples a MuJoCo heightfield may have. Each sample costs about 40 bytes (our
#: float64 heights and the surface map, MuJoCo's float32 copy and its collision data), so
#: 25 million is about 1 GiB: safe beside other jobs on a 24 GiB machine, and 400x the park's
#: 62 500 samples at 0.5 m. Beyond it a world would swap or be killed rather than fail cleanly.
MAX_HFIELD_CELLS = 25_000_000
