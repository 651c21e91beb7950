# What happened to one object when the cell packed it.
builtin_interfaces/Time stamp
string order_id
string object                 # catalog name
uint32 index                  # position in the order as executed, from 0
geometry_msgs/Pose pose       # final pose in the world frame
bool in_box
string[] fragile_below        # fragile objects this one ended up resting on
float64[] peak_load           # peak load (N) each of them carried, one per fragile_below
float64[] load_limit          # their limits (N), one per fragile_below
string note                   # why it is not in the box, or other remarks
