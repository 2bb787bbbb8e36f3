<?xml version="1.0" encoding="UTF-8"?>
<!-- The paper's case study: heat a cup of corn in the microwave oven, replanning when people
     interfere. The Plan node expands into the compiled ASP plan at run time. -->
<root BTCPP_format="4" main_tree_to_execute="Popcorn">
  <BehaviorTree ID="Popcorn">
    <Timeout name="within five minutes" msec="300000">
      <Plan name="heat the popcorn" domain="../domains/kitchen.lp" instance="../domains/instances/popcorn.lp"
            goal="cooked(corn)"/>
    </Timeout>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Plan">
      <input_port name="domain">ASP domain file</input_port>
      <input_port name="instance">ASP instance: static facts, prior state h(F,0), goals</input_port>
      <input_port name="goal">goal fluents, separated by ';'</input_port>
      <input_port name="constraints">user constraints over step t, each starting with ':-'</input_port>
      <input_port name="horizon">most plan steps</input_port>
    </Action>
    <Action ID="Skill"><input_port name="action">an ASP action, e.g. open(oven)</input_port></Action>
  </TreeNodesModel>
</root>
