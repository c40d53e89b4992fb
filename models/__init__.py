"""The ROS-style package `drake_hand` (package.xml + SDF); see drake_hand.models_path()."""
