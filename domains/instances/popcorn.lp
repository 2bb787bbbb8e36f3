% popcorn.lp -- the paper's case study: heat a cup of corn in the microwave oven.
% The robot stands at the table beside the cup; the oven (door closed) stands on the counter.
place(table). place(counter).
oven(oven). located(oven,counter). button(button,oven).
object(cup). food(corn,cup).
object(bottle). object(pen). object(box).

h(robot_at(table),0).
h(on(cup,table),0).   h(outagent(cup),0).
h(on(bottle,counter),0). h(outagent(bottle),0).
h(on(pen,table),0).   h(outagent(pen),0).
h(on(box,table),0).   h(outagent(box),0).
h(door_close(oven),0).

goal(cooked(corn)).
% what the things look like (the simulated kitchen's colours): only words use them
colour(cup,blue). colour(bottle,green). colour(pen,pink). colour(box,teal). colour(button,red).
size(box,big). size(bottle,big). size(cup,small). size(pen,small).
