# One object of a demonstration scene, as it was on the table when the scene started.
string name                 # canonical object name, e.g. "004 sugar box"
uint64 instance             # tells copies of one object apart within a scene
string raw_id               # the id as the data has it, e.g. "004 sugar box-8620"
geometry_msgs/Pose pose     # world frame (REP 103: metres, right-handed, Z up)
