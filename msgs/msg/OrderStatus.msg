# Where an order stands; published on /order_status by every node that moves it on.
uint8 ACCEPTED=1
uint8 REJECTED=2
uint8 PLANNED=3
uint8 EXECUTING=4
uint8 DONE=5
uint8 FAILED=6
uint8 CANCELED=7        # stopped on request after the object in hand; what is in the box stays
# Why an order is REJECTED, FAILED or CANCELED: reason_code, for a client to branch on; reason
# says it in words.
uint8 REASON_NONE=0             # ACCEPTED, PLANNED, EXECUTING, DONE
uint8 REASON_INVALID_ORDER=1    # no items, an item not in the catalog or not on the table, too many, a bad layout, an id used before
uint8 REASON_BOX_FULL=2         # what is left fits nowhere in the box; everything else is packed
uint8 REASON_OUTSIDE_THE_BOX=3  # everything was placed, but something ended outside the box
uint8 REASON_ARM_FAILED=4       # the arm could not follow a path, or the cell could not be set up
uint8 REASON_PLANNER_FAILED=5   # the planner erred, did not answer, found no plan, or asked for what is not on the table
uint8 REASON_PLACER_FAILED=6    # the placer refused the request or did not answer
uint8 REASON_CANCELED=7         # stopped on request
uint8 REASON_INTERRUPTED=8      # the node packing it was stopped, or crashed mid-order
builtin_interfaces/Time stamp
string order_id
uint8 state
string reason
uint8 reason_code
