<?xml version="1.0" encoding="UTF-8"?>
<!-- The popcorn case study in the whole flat (kitchen and bedroom), keeping out of the bedroom:
     the constraint binds the plan and, in the simulated kitchen, the path planner (a forbidden
     region on every route). -->
<root BTCPP_format="4" main_tree_to_execute="PopcornFlat">
  <BehaviorTree ID="PopcornFlat">
    <Timeout name="within five minutes" msec="300000">
      <Plan name="heat the popcorn, out of the bedroom" domain="../domains/kitchen.lp" instance="../domains/instances/popcorn_flat.lp"
            goal="cooked(corn)" constraints=":- h(robot_at(bedroom),t)."/>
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
