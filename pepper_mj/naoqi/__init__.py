"""The robot side: NAOqi memory values to the 6-D state (more of the bridge to come)."""
