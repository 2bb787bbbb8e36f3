<?xml version="1.0" encoding="UTF-8"?>
<!-- The same flat with 200 things (domains/instances/household_large_200.lp): "bring me the cup
     from the fridge". The fridge is shut: open it, take the cup out, carry it to the sofa. -->
<root BTCPP_format="4" main_tree_to_execute="FetchFromFridge">
  <BehaviorTree ID="FetchFromFridge">
    <Plan name="bring the cup" domain="../domains/household.lp" instance="../domains/instances/household_large_200.lp"
          goal="delivered(cup1)"/>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Plan">
      <input_port name="domain"/><input_port name="instance"/><input_port name="goal"/>
      <input_port name="constraints"/><input_port name="horizon"/>
    </Action>
  </TreeNodesModel>
</root>
