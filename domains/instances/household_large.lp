% household_large.lp -- a flat of seven rooms and 50 things (issue 15: the planner at household scale).
% For household.lp. Rooms joined by eight doors (four closed), 22 places, five containers
% (fridge, cupboard, wardrobe, drawer, cabinet), the user on the sofa. The robot stands in the
% hallway. Default task: bring the user the phone from the study (both doors into the study are
% closed). household_large_200.lp adds 150 more things.
% Generated once by a fixed-seed script (the objects' places drawn at random); edit freely.
% Run standalone:  python -m kejia_bt.iclingo domains/household.lp domains/instances/household_large.lp

room(living). room(hallway). room(kitchen). room(dining). room(bedroom). room(study). room(bathroom).
door(d_lh,living,hallway). door(d_hk,hallway,kitchen). door(d_kd,kitchen,dining). door(d_dl,dining,living). door(d_hb,hallway,bedroom). door(d_bs,bedroom,study). door(d_hs,hallway,study). door(d_hw,hallway,bathroom).
place(sofa,living). place(coffee_table,living). place(tv_stand,living). place(bookshelf,living).
place(shoe_rack,hallway). place(console,hallway).
place(counter,kitchen). place(fridge_front,kitchen). place(cupboard_front,kitchen). place(sink,kitchen). place(stove,kitchen).
place(dining_table,dining). place(sideboard,dining).
place(bed,bedroom). place(nightstand,bedroom). place(wardrobe_front,bedroom). place(dresser,bedroom).
place(desk,study). place(shelf,study). place(drawer_front,study).
place(washbasin,bathroom). place(cabinet_front,bathroom).
container(fridge,fridge_front). container(cupboard,cupboard_front). container(wardrobe,wardrobe_front). container(drawer,drawer_front). container(cabinet,cabinet_front).
user_at(sofa).

h(robot_in(hallway),0). h(robot_at(console),0).
h(door_open(d_lh),0). h(door_open(d_hk),0). h(door_closed(d_kd),0). h(door_open(d_dl),0). h(door_open(d_hb),0). h(door_closed(d_bs),0). h(door_closed(d_hs),0). h(door_closed(d_hw),0).
h(shut(fridge),0). h(shut(cupboard),0). h(shut(wardrobe),0). h(shut(drawer),0). h(shut(cabinet),0).

object(cup1). object(mug1). object(plate1). object(bowl1). object(book1). object(pen1). object(remote1). object(phone1). object(glass1). object(spoon1).
object(fork1). object(knife1). object(towel1). object(sock1). object(shirt1). object(apple1). object(banana1). object(bottle1). object(can1). object(box1).
object(keys1). object(wallet1). object(charger1). object(lamp1). object(candle1). object(vase1). object(toy1). object(ball1). object(sponge1). object(soap1).
object(cup2). object(mug2). object(plate2). object(bowl2). object(book2). object(pen2). object(remote2). object(phone2). object(glass2). object(spoon2).
object(fork2). object(knife2). object(towel2). object(sock2). object(shirt2). object(apple2). object(banana2). object(bottle2). object(can2). object(box2).
h(in(cup1,fridge),0). h(outagent(cup1),0).
h(on(mug1,shelf),0). h(outagent(mug1),0).
h(on(plate1,shelf),0). h(outagent(plate1),0).
h(on(bowl1,counter),0). h(outagent(bowl1),0).
h(in(book1,fridge),0). h(outagent(book1),0).
h(on(pen1,nightstand),0). h(outagent(pen1),0).
h(on(remote1,sofa),0). h(outagent(remote1),0).
h(on(glass1,sink),0). h(outagent(glass1),0).
h(on(spoon1,bookshelf),0). h(outagent(spoon1),0).
h(on(fork1,sofa),0). h(outagent(fork1),0).
h(in(knife1,cabinet),0). h(outagent(knife1),0).
h(in(towel1,drawer),0). h(outagent(towel1),0).
h(on(sock1,dresser),0). h(outagent(sock1),0).
h(on(shirt1,washbasin),0). h(outagent(shirt1),0).
h(in(apple1,drawer),0). h(outagent(apple1),0).
h(on(banana1,sink),0). h(outagent(banana1),0).
h(on(bottle1,sink),0). h(outagent(bottle1),0).
h(on(can1,dining_table),0). h(outagent(can1),0).
h(on(box1,dresser),0). h(outagent(box1),0).
h(on(keys1,bookshelf),0). h(outagent(keys1),0).
h(in(wallet1,wardrobe),0). h(outagent(wallet1),0).
h(in(charger1,wardrobe),0). h(outagent(charger1),0).
h(on(lamp1,washbasin),0). h(outagent(lamp1),0).
h(on(candle1,dresser),0). h(outagent(candle1),0).
h(on(vase1,counter),0). h(outagent(vase1),0).
h(on(toy1,shelf),0). h(outagent(toy1),0).
h(on(ball1,washbasin),0). h(outagent(ball1),0).
h(on(sponge1,coffee_table),0). h(outagent(sponge1),0).
h(on(soap1,nightstand),0). h(outagent(soap1),0).
h(on(cup2,console),0). h(outagent(cup2),0).
h(on(mug2,bed),0). h(outagent(mug2),0).
h(in(plate2,cabinet),0). h(outagent(plate2),0).
h(in(bowl2,cupboard),0). h(outagent(bowl2),0).
h(on(book2,nightstand),0). h(outagent(book2),0).
h(on(pen2,sofa),0). h(outagent(pen2),0).
h(on(remote2,dining_table),0). h(outagent(remote2),0).
h(on(phone2,nightstand),0). h(outagent(phone2),0).
h(on(glass2,console),0). h(outagent(glass2),0).
h(on(spoon2,sofa),0). h(outagent(spoon2),0).
h(on(fork2,sink),0). h(outagent(fork2),0).
h(on(knife2,bed),0). h(outagent(knife2),0).
h(on(towel2,bed),0). h(outagent(towel2),0).
h(on(sock2,stove),0). h(outagent(sock2),0).
h(on(shirt2,sofa),0). h(outagent(shirt2),0).
h(on(apple2,washbasin),0). h(outagent(apple2),0).
h(on(banana2,washbasin),0). h(outagent(banana2),0).
h(on(bottle2,counter),0). h(outagent(bottle2),0).
h(on(can2,coffee_table),0). h(outagent(can2),0).
h(on(box2,bed),0). h(outagent(box2),0).
h(on(phone1,desk),0). h(outagent(phone1),0).

goal(delivered(phone1)).
