# An order to pack: the items that go into one box.
builtin_interfaces/Time stamp
string order_id
string[] items          # catalog object names; repeats mean copies
geometry_msgs/PoseArray layout  # optional: where each item lies on the table, one pose per item in
                                # the order of `items`, in header.frame_id ("world", or "box": from
                                # the box's centre); no poses = not known (planned without a layout)
