<?xml version="1.0" encoding="UTF-8"?>
<!-- Who may do what in the packing cell (SROS2 policy format). `packing keystore enclave`
     turns each enclave below into signed DDS permissions; everything not listed is denied.
     Names are ROS names in the profile's namespace. Every profile also gets what each ROS 2
     node opens by itself: ros_discovery_info, /rosout, /parameter_events, /clock and the
     node's own parameter services. -->
<policy version="0.2.0">
  <enclaves>
    <enclave path="/packing_cell/intake">
      <profiles>
        <profile ns="/" node="intake">
          <!-- The action /pack_order is its three services and two topics (ROS 2's layout). -->
          <topics subscribe="ALLOW">
            <topic>orders</topic>
            <topic>order_status</topic>
            <topic>packing_sequence</topic>
            <topic>placements</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>order_status</topic>
            <topic>orders/accepted</topic>
            <topic>orders/cancel</topic>
            <topic>pack_order/_action/feedback</topic>
            <topic>pack_order/_action/status</topic>
          </topics>
          <services reply="ALLOW">
            <service>pack_order/_action/send_goal</service>
            <service>pack_order/_action/cancel_goal</service>
            <service>pack_order/_action/get_result</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/packing_cell/planner">
      <profiles>
        <profile ns="/" node="planner">
          <topics subscribe="ALLOW">
            <topic>orders/accepted</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>order_status</topic>
            <topic>packing_sequence</topic>
          </topics>
          <services reply="ALLOW">
            <service>next_object</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/packing_cell/arm_sim">
      <profiles>
        <profile ns="/" node="arm_sim">
          <topics subscribe="ALLOW">
            <topic>packing_sequence</topic>
            <topic>orders/cancel</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>order_status</topic>
            <topic>placements</topic>
            <topic>joint_states</topic>
            <topic>tf</topic>
            <topic>clock</topic>
          </topics>
          <services request="ALLOW">
            <service>next_object</service>
            <service>place_object</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/packing_cell/placer">
      <profiles>
        <profile ns="/" node="placer">
          <services reply="ALLOW">
            <service>place_object</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/packing_cell/vr_sim">
      <profiles>
        <profile ns="/" node="vr_sim">
          <topics subscribe="ALLOW">
            <topic>recorder/status</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>/vr/headset/pose</topic>
            <topic>/vr/controller/pose</topic>
            <topic>/vr/controller/grip</topic>
            <topic>/demo/scene</topic>
            <topic>/demo/pick</topic>
            <topic>/demo/place</topic>
            <topic>clock</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/packing_cell/recorder">
      <profiles>
        <profile ns="/" node="recorder">
          <!-- A recorder records whatever topics it is told to: it may read every topic. -->
          <topics subscribe="ALLOW">
            <topic>*</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>recorder/status</topic>
          </topics>
          <services reply="ALLOW">
            <service>recorder/start</service>
            <service>recorder/stop</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/packing_cell/cell_description">
      <profiles>
        <profile ns="/" node="cell_description">
          <topics subscribe="ALLOW">
            <topic>packing_sequence</topic>
            <topic>order_status</topic>
            <topic>placements</topic>
            <topic>tf</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>robot_description</topic>
            <topic>cell_markers</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/packing_cell/viz">
      <profiles>
        <profile ns="/" node="viz">
          <topics subscribe="ALLOW">
            <topic>orders/accepted</topic>
            <topic>order_status</topic>
            <topic>packing_sequence</topic>
            <topic>placements</topic>
            <topic>joint_states</topic>
            <topic>tf</topic>
            <topic>robot_description</topic>
            <topic>cell_markers</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
    <!-- The operator's tools: `packing order`, `packing next` (node packing_cli_<pid>). -->
    <enclave path="/packing_cell/client">
      <profiles>
        <profile ns="/" node="packing_cli_*">
          <topics publish="ALLOW">
            <topic>orders</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>order_status</topic>
            <topic>packing_sequence</topic>
            <topic>placements</topic>
            <topic>pack_order/_action/feedback</topic>
            <topic>pack_order/_action/status</topic>
          </topics>
          <services request="ALLOW">
            <service>pack_order/_action/send_goal</service>
            <service>pack_order/_action/cancel_goal</service>
            <service>pack_order/_action/get_result</service>
            <service>next_object</service>
            <service>place_object</service>
            <service>recorder/start</service>
            <service>recorder/stop</service>
          </services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
