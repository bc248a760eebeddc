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

# ---------------------------------------------------------------------- hostile inputs
# Every reader checks these against sizes declared in headers BEFORE it allocates, so a small
# crafted file cannot cost gigabytes or minutes. Each value leaves a wide margin over the
# largest legitimate input.

#: Largest grid (rows x cols) a model or network may declare: 2000 x 2000 cells. The paper's
#: park is 17 x 17; a dense per-cell array of this size is 32 MB, so a 33-byte header can no
#: longer ask for 2 GB (a 16000 x 16000 shape did).
MAX_GRID_CELLS = 4_000_000
#: Largest side of a grid (rows or cols): a 1 x 4 000 000 strip is legal but longer is not.
MAX_GRID_SIDE = 4_000_000
#: Most waypoints in a model: one per grid cell of the largest grid (1000 x 1000 park, 8-connected).
MAX_MODEL_NODES = 1_000_000
#: Most directed edges: 8 per waypoint of the largest model (the 8-neighbourhood).
MAX_MODEL_EDGES = 8 * MAX_MODEL_NODES
#: Most cost layers in a model (the authors' files have 6, we plan with 4).
MAX_LAYERS = 64
#: Largest model file on disk (a 1000 x 1000 park with 4 layers is ~150 MB deflated).
MAX_MODEL_FILE_BYTES = 1 << 30
#: Most bytes decompressed from one model or NPZ file, summed over the members read: a
#: 1000 x 1000 8-connected park with 4 layers needs ~370 MB, so an NPZ "zip bomb" stops here.
MAX_MODEL_UNCOMPRESSED_BYTES = 512 << 20
#: Most members in an NPZ the readers open (a model has 7; truth.npz one per layer).
MAX_NPZ_MEMBERS = 256
#: Largest .npy header (numpy's own default limit; ours are ~120 bytes).
MAX_NPY_HEADER_BYTES = 10_000
#: Largest JSON document read (meta.json, config.json, store meta): meta of the largest model
#: lists a legacy id and a visit count per node, ~16 MB.
MAX_JSON_BYTES = 32 << 20
#: Deepest nesting of a JSON document (ours nest 4 deep); Python's parser recurses, so deep
#: nesting must be refused before parsing.
MAX_JSON_DEPTH = 64
#: Largest authors' network pickle read: the released 17 x 17 networks are 130 kB, a
#: 200 x 200 one would be ~20 MB.
MAX_PICKLE_BYTES = 32 << 20
#: Objects a network pickle may build, as bytes of Python objects per byte of pickle (CPython
#: object sizes, counted by the unpickler as it goes): the released files need 12 (tracemalloc
#: measures a peak of 11x); past 30 the unpickler stops, so no crafted pickle allocates more
#: than ~30x its size, whatever its opcodes.
MAX_PICKLE_ALLOC_FACTOR = 30
#: Deepest nesting of a TOML sweep SPEC (ours nest 3 deep); tomllib recurses.
MAX_TOML_DEPTH = 32
#: Largest sweep SPEC file (ours are a few hundred bytes).
MAX_SPEC_BYTES = 1 << 20
#: Most cells one sweep may have: each trains a run (minutes), so 100 000 cells is months of
#: compute; the count is the product of the axis lengths, checked before any cell is built.
MAX_SWEEP_CELLS = 100_000
#: Largest text field of a store row (a JSON path of the largest model, ~30 MB, is refused
#: well before memory is at risk).
MAX_STORE_TEXT_BYTES = 64 << 20
#: Most terrain samples a MuJoCo heightfield may have. Each sample costs about 40 bytes (our
#: float64 heights and the surface map, MuJoCo's float32 copy and its collision data), so
#: 25 million is about 1 GiB: safe beside other jobs on a 24 GiB machine, and 400x the park's
#: 62 500 samples at 0.5 m. Beyond it a world would swap or be killed rather than fail cleanly.
MAX_HFIELD_CELLS = 25_000_000
#: Largest map (neurons) on which a plan's summary counts the paper's echo re-fires unasked.
#: Counting them replays Eqs. 1-4 with recovery: every neuron re-fires about once per |beta|
#: steps until the goal fires, so the work grows with neurons x goal time (36 s on a
#: 1000 x 1000 map, against 10 ms for the plan); 100 000 neurons take well under a second.
REFIRES_AUTO_MAX_NODES = 100_000
