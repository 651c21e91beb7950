# An order to pack: the items that go into one box.
builtin_interfaces/Time stamp
string order_id
string[] items          # catalog object names; repeats mean copies
