# Contact state of one foot, world frame.
string name
bool in_contact
geometry_msgs/Wrench wrench   # total contact wrench on the foot, about the foot's COP point, world frame
geometry_msgs/Point cop       # centre of pressure, world frame (valid if in_contact)
