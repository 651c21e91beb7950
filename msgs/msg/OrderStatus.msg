# Where an order stands; published on /order_status by every node that moves it on.
uint8 ACCEPTED=1
uint8 REJECTED=2
uint8 PLANNED=3
uint8 EXECUTING=4
uint8 DONE=5
uint8 FAILED=6
uint8 CANCELED=7        # stopped on request after the object in hand; what is in the box stays
builtin_interfaces/Time stamp
string order_id
uint8 state
string reason
