<?xml version="1.0" encoding="UTF-8"?>
<!-- "Grasp the coffee from the dining table for me, and don't enter the bedroom."
     If the plan fails for good, the fallback tells the user instead of acting. -->
<root BTCPP_format="4" main_tree_to_execute="DeliverCoffee">
  <BehaviorTree ID="DeliverCoffee">
    <Fallback name="deliver or give up">
      <Retry name="two tries" num_attempts="2">
        <Plan name="bring the coffee" domain="../domains/household.lp" instance="../domains/instances/coffee.lp"
              goal="delivered(coffee)" constraints=":- h(robot_in(bedroom),t)."/>
      </Retry>
      <ForceFailure name="report failure">
        <AlwaysSuccess name="tell the user"/>
      </ForceFailure>
    </Fallback>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Plan">
      <input_port name="domain"/><input_port name="instance"/><input_port name="goal"/>
      <input_port name="constraints"/><input_port name="horizon"/>
    </Action>
  </TreeNodesModel>
</root>
