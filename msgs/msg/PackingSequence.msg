# The planned packing order of an accepted order.
builtin_interfaces/Time stamp
string order_id
string method           # e.g. "beam3"
string[] objects        # every item of the order, in packing order
float64[] scores        # one per object: the model's probability for that step
