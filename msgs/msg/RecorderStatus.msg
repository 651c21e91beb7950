# What the recorder has (published on recorder/status on every scene change, every 100 messages
# and every 200 ms while recording). A replayer may pace itself on it.
builtin_interfaces/Time stamp
bool recording
string bag                  # the bag directory being written ("" when not recording)
string scene_id             # the scene being recorded ("" before the first /demo/scene)
uint32 scene_expected       # messages /demo/scene announced for that scene on recorded topics
uint32 scene_received       # messages of that scene received so far
uint32 scenes_complete      # scenes whose announced messages all arrived
uint32 scenes_incomplete    # scenes that ended short of what they announced
uint64 received             # messages received since recording started
uint64 written              # messages handed to the bag writer without error
uint64 dropped              # messages lost (write errors, e.g. disk full)
