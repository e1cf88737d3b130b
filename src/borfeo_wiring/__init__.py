"""ROS glue shared by borfeo's nodes: parameters and message conversions.

Kept apart from borfeo_ros (the ROS-free core) so the core never imports rospy.
"""
