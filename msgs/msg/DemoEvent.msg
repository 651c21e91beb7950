# A pick or a place of a demonstration (/demo/pick, /demo/place).
std_msgs/Header header      # stamp: when it happened; frame_id: "world"
string scene_id             # e.g. "p10_s1"
string object               # canonical object name, e.g. "004 sugar box"
uint64 instance             # which copy of that object
string id                   # the placement id as the data has it, e.g. "004 sugar box(Clone)-8620"
uint32 index                # position in the scene's list of placements (re-placements included)
geometry_msgs/Pose pose     # the object's world pose: at pick-up (pick) or at release (place)
geometry_msgs/Pose grasp    # the grasp pose, in the object's frame
