# Phase of the separation and how far the cap's tracked points are from the drogue-pack
# envelope. Published every step while separating and once at the end (transient local, so a
# late subscriber sees the current phase).

# Waiting for a command.
uint8 IDLE=0
# A separation is running.
uint8 SEPARATING=1
# The run ended with every tracked point outside the pack envelope.
uint8 CLEARED=2
# A tracked point entered the pack envelope (see ContactEvent).
uint8 CONTACT=3
# The last command was refused; `detail` says why.
uint8 REJECTED=4
# The run was stopped before its end: its ~/separate goal was canceled. The numbers are those of
# the last step taken.
uint8 CANCELED=5

# stamp: time of the sample; frame_id: the booster frame.
std_msgs/Header header

# One of the constants above.
uint8 phase

# The SeparationCommand id this status belongs to (0 before any command).
uint32 command_id

# Time since separation, s.
float64 elapsed

# Smallest signed distance of any tracked point to the pack outline, m: positive outside the
# pack, negative inside (booster frame, pitch plane).
float64 clearance

# Smallest clearance of the outlines over the contact check's window (from the vehicle's
# check_after_s on, continuously between the steps), m: it never rises once the window has
# started. Before the window (CapState.checking false) it is the current `clearance`.
float64 min_clearance

# Axial separation of the cap from its mated position along the booster axis, m.
float64 axial_separation

# Why: the reason for REJECTED, empty otherwise.
string detail
