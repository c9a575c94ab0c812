"""Runs recorded as MCAP with standard ROS 2 messages, and read back for a replay.

``ros_frames`` maps homovis's poses to REP-103/105 frames; ``messages`` builds the ROS 2
messages; ``mcap_recording.Recording`` writes a run, frame by frame; ``replay`` reads what a
replay needs back (``homovis track`` on a recording).
"""
