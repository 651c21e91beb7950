# The Foxglove WebSocket bridge (nodes/viz/README.md). Loopback only by default: set address to
# 0.0.0.0 to let other machines connect (the protocol has no authentication).
viz:
  ros__parameters:
    address: 127.0.0.1
    port: 8765
    tcp_nodelay: true
