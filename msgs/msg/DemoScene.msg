# A demonstration scene starts: who packs, what is on the table, and what the stream will hold.
# Published once per scene on /demo/scene, before any other message of that scene.
std_msgs/Header header      # stamp: scene start; frame_id: "world"
string scene_id             # e.g. "p10_s1"
string participant          # e.g. "p10"
DemoObject[] objects        # the table at the start
string[] topics             # topics this scene publishes on after this message ...
uint32[] counts             # ... and how many messages on each (a recorder checks it got them all)
