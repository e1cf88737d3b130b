"""ROS-free analysis of borfeo studies (human ratings, stimulus export)."""
