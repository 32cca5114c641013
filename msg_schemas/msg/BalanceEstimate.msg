# Every balance point from one robot state, with the centroidal quantities they came from.
uint8 STANCE_NONE=0
uint8 STANCE_LEFT=1
uint8 STANCE_RIGHT=2
uint8 STANCE_DOUBLE=3

std_msgs/Header header               # stamp of the input state; frame_id "world"
geometry_msgs/Point com              # C, m
geometry_msgs/Vector3 com_velocity   # v_C, m/s
geometry_msgs/Vector3 angular_momentum  # k_C, centroidal angular momentum, N m s
geometry_msgs/Vector3 average_angular_velocity  # omega_C = I_C^-1 k_C, rad/s
geometry_msgs/Point cog              # G, ground projection of C, m
geometry_msgs/Point cop              # measured COP (valid if cop_valid)
bool cop_valid
geometry_msgs/Polygon support_polygon  # convex hull of soles in contact, world frame
uint8 stance
geometry_msgs/Point anchor           # SFPE anchor A0
BalancePoint icp
BalancePoint dcm
BalancePoint fpe
BalancePoint fpe3d
BalancePoint gfpe
BalancePoint sfpe
float64 sfpe_energy                  # E0, J
float64 sfpe_threshold               # m g l0, J
float64 sfpe_alpha                   # half leg separation alpha, rad (0 when no step)
float64 compute_time                 # s, wall time of the estimator call
