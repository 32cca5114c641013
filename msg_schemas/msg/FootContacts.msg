std_msgs/Header header
FootContact[] feet
