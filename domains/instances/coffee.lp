% coffee.lp -- "grasp the coffee from the dining table for me".
% Rooms: living -- bedroom -- dining is the short way; living -- hallway -- kitchen -- dining the long one.
room(living). room(bedroom). room(dining). room(hallway). room(kitchen).
door(d1,living,bedroom). door(d2,bedroom,dining).
door(d3,living,hallway). door(d4,hallway,kitchen). door(d5,kitchen,dining).
place(sofa,living). place(bed,bedroom). place(dining_table,dining). place(counter,kitchen).
place(fridge_front,kitchen). place(shelf,hallway).
container(fridge,fridge_front).
object(coffee). object(milk). object(book).
user_at(sofa).

h(robot_in(living),0). h(robot_at(sofa),0).
h(door_open(d1),0). h(door_open(d2),0). h(door_open(d3),0). h(door_open(d4),0). h(door_closed(d5),0).
h(on(coffee,dining_table),0). h(outagent(coffee),0).
h(in(milk,fridge),0). h(outagent(milk),0). h(shut(fridge),0).
h(on(book,bed),0). h(outagent(book),0).

goal(delivered(coffee)).
