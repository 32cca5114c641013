# One balance point (ICP, DCM, FPE, 3D FPE, GFPE or SFPE) on the ground, world frame.
# Status codes (see balance_estimators/status.py, which is the single source of truth):
uint8 STATUS_OK=0
uint8 STATUS_NO_CONTACT=1       # no foot in contact: no support polygon, no anchor
uint8 STATUS_ZERO_VELOCITY=2    # at rest: the point is the COG (or its own at-rest definition)
uint8 STATUS_COM_BELOW_ANCHOR=3 # COM at or below the anchor/ground height
uint8 STATUS_NO_ROOT=4          # more energy than any admissible leg separation absorbs
uint8 STATUS_DEGENERATE=5       # geometry undefined (e.g. zero horizontal momentum for the 3D FPE plane)
uint8 STATUS_AT_THRESHOLD=6     # SFPE: E0 exactly at m*g*l0
uint8 STATUS_INVALID_INPUT=7    # the input state was rejected (NaN, unknown joints, stale)
uint8 STATUS_DISABLED=8         # this estimator is not enabled

string name
geometry_msgs/Point point
bool valid
bool step_needed
uint8 status
