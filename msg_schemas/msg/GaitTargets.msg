# Task-space targets from the gait state machine (thesis section 3.2).
uint8 FOOT_NONE=0
uint8 FOOT_LEFT=1
uint8 FOOT_RIGHT=2

std_msgs/Header header
string state                       # Stand, Lean, Push, Lift, Swing, Drop, Settle
uint8 stance_foot
uint8 swing_foot
geometry_msgs/Point com_position
geometry_msgs/Vector3 com_velocity
geometry_msgs/Pose left_foot
geometry_msgs/Twist left_foot_velocity
geometry_msgs/Pose right_foot
geometry_msgs/Twist right_foot_velocity
string reference_estimator         # sfpe, fpe3d or icp
geometry_msgs/Point reference_point  # filtered balance point used for stepping
geometry_msgs/Point tracking_point   # the point the swing foot is sent to
