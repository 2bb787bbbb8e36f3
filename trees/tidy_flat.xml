<?xml version="1.0" encoding="UTF-8"?>
<!-- The planner at household scale (domains/instances/household_large.lp: seven rooms, 50 things,
     five containers): "bring me the phone from the study, then put the remote back on the
     coffee table, and don't go into the bathroom". Only the things the task touches are grounded. -->
<root BTCPP_format="4" main_tree_to_execute="TidyFlat">
  <BehaviorTree ID="TidyFlat">
    <Sequence name="bring and tidy">
      <Plan name="bring the phone" domain="../domains/household.lp" instance="../domains/instances/household_large.lp"
            goal="delivered(phone1)" constraints=":- h(robot_in(bathroom),t)."/>
      <Plan name="put the remote back" domain="../domains/household.lp" instance="../domains/instances/household_large.lp"
            goal="on(remote1,coffee_table)" constraints=":- h(robot_in(bathroom),t)."/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Plan">
      <input_port name="domain"/><input_port name="instance"/><input_port name="goal"/>
      <input_port name="constraints"/><input_port name="horizon"/>
    </Action>
  </TreeNodesModel>
</root>
