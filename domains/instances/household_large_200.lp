% household_large_200.lp -- household_large.lp with 150 more things: 200 in all (issue 15).
% Run standalone:  python -m kejia_bt.iclingo domains/household.lp domains/instances/household_large_200.lp
#include "household_large.lp".

object(keys2). object(wallet2). object(charger2). object(lamp2). object(candle2). object(vase2). object(toy2). object(ball2). object(sponge2). object(soap2).
object(cup3). object(mug3). object(plate3). object(bowl3). object(book3). object(pen3). object(remote3). object(phone3). object(glass3). object(spoon3).
object(fork3). object(knife3). object(towel3). object(sock3). object(shirt3). object(apple3). object(banana3). object(bottle3). object(can3). object(box3).
object(keys3). object(wallet3). object(charger3). object(lamp3). object(candle3). object(vase3). object(toy3). object(ball3). object(sponge3). object(soap3).
object(cup4). object(mug4). object(plate4). object(bowl4). object(book4). object(pen4). object(remote4). object(phone4). object(glass4). object(spoon4).
object(fork4). object(knife4). object(towel4). object(sock4). object(shirt4). object(apple4). object(banana4). object(bottle4). object(can4). object(box4).
object(keys4). object(wallet4). object(charger4). object(lamp4). object(candle4). object(vase4). object(toy4). object(ball4). object(sponge4). object(soap4).
object(cup5). object(mug5). object(plate5). object(bowl5). object(book5). object(pen5). object(remote5). object(phone5). object(glass5). object(spoon5).
object(fork5). object(knife5). object(towel5). object(sock5). object(shirt5). object(apple5). object(banana5). object(bottle5). object(can5). object(box5).
object(keys5). object(wallet5). object(charger5). object(lamp5). object(candle5). object(vase5). object(toy5). object(ball5). object(sponge5). object(soap5).
object(cup6). object(mug6). object(plate6). object(bowl6). object(book6). object(pen6). object(remote6). object(phone6). object(glass6). object(spoon6).
object(fork6). object(knife6). object(towel6). object(sock6). object(shirt6). object(apple6). object(banana6). object(bottle6). object(can6). object(box6).
object(keys6). object(wallet6). object(charger6). object(lamp6). object(candle6). object(vase6). object(toy6). object(ball6). object(sponge6). object(soap6).
object(cup7). object(mug7). object(plate7). object(bowl7). object(book7). object(pen7). object(remote7). object(phone7). object(glass7). object(spoon7).
object(fork7). object(knife7). object(towel7). object(sock7). object(shirt7). object(apple7). object(banana7). object(bottle7). object(can7). object(box7).
h(on(keys2,coffee_table),0). h(outagent(keys2),0).
h(in(wallet2,wardrobe),0). h(outagent(wallet2),0).
h(on(charger2,dining_table),0). h(outagent(charger2),0).
h(on(lamp2,counter),0). h(outagent(lamp2),0).
h(on(candle2,console),0). h(outagent(candle2),0).
h(on(vase2,nightstand),0). h(outagent(vase2),0).
h(on(toy2,washbasin),0). h(outagent(toy2),0).
h(on(ball2,desk),0). h(outagent(ball2),0).
h(on(sponge2,coffee_table),0). h(outagent(sponge2),0).
h(on(soap2,bed),0). h(outagent(soap2),0).
h(on(cup3,sideboard),0). h(outagent(cup3),0).
h(on(mug3,dresser),0). h(outagent(mug3),0).
h(on(plate3,washbasin),0). h(outagent(plate3),0).
h(in(bowl3,cupboard),0). h(outagent(bowl3),0).
h(in(book3,fridge),0). h(outagent(book3),0).
h(in(pen3,cupboard),0). h(outagent(pen3),0).
h(in(remote3,cabinet),0). h(outagent(remote3),0).
h(on(phone3,washbasin),0). h(outagent(phone3),0).
h(on(glass3,console),0). h(outagent(glass3),0).
h(on(spoon3,desk),0). h(outagent(spoon3),0).
h(on(fork3,washbasin),0). h(outagent(fork3),0).
h(on(knife3,bed),0). h(outagent(knife3),0).
h(on(towel3,bed),0). h(outagent(towel3),0).
h(on(sock3,desk),0). h(outagent(sock3),0).
h(in(shirt3,drawer),0). h(outagent(shirt3),0).
h(on(apple3,desk),0). h(outagent(apple3),0).
h(on(banana3,sink),0). h(outagent(banana3),0).
h(on(bottle3,shelf),0). h(outagent(bottle3),0).
h(on(can3,bed),0). h(outagent(can3),0).
h(on(box3,desk),0). h(outagent(box3),0).
h(on(keys3,desk),0). h(outagent(keys3),0).
h(on(wallet3,desk),0). h(outagent(wallet3),0).
h(on(charger3,sink),0). h(outagent(charger3),0).
h(on(lamp3,console),0). h(outagent(lamp3),0).
h(on(candle3,stove),0). h(outagent(candle3),0).
h(on(vase3,shelf),0). h(outagent(vase3),0).
h(on(toy3,washbasin),0). h(outagent(toy3),0).
h(on(ball3,washbasin),0). h(outagent(ball3),0).
h(on(sponge3,dresser),0). h(outagent(sponge3),0).
h(on(soap3,counter),0). h(outagent(soap3),0).
h(on(cup4,bed),0). h(outagent(cup4),0).
h(on(mug4,tv_stand),0). h(outagent(mug4),0).
h(on(plate4,sideboard),0). h(outagent(plate4),0).
h(on(bowl4,counter),0). h(outagent(bowl4),0).
h(on(book4,bookshelf),0). h(outagent(book4),0).
h(in(pen4,fridge),0). h(outagent(pen4),0).
h(on(remote4,sink),0). h(outagent(remote4),0).
h(on(phone4,bookshelf),0). h(outagent(phone4),0).
h(on(glass4,shoe_rack),0). h(outagent(glass4),0).
h(on(spoon4,sink),0). h(outagent(spoon4),0).
h(on(fork4,coffee_table),0). h(outagent(fork4),0).
h(on(knife4,coffee_table),0). h(outagent(knife4),0).
h(in(towel4,wardrobe),0). h(outagent(towel4),0).
h(in(sock4,fridge),0). h(outagent(sock4),0).
h(in(shirt4,fridge),0). h(outagent(shirt4),0).
h(in(apple4,fridge),0). h(outagent(apple4),0).
h(on(banana4,shoe_rack),0). h(outagent(banana4),0).
h(on(bottle4,console),0). h(outagent(bottle4),0).
h(on(can4,washbasin),0). h(outagent(can4),0).
h(on(box4,nightstand),0). h(outagent(box4),0).
h(on(keys4,sink),0). h(outagent(keys4),0).
h(in(wallet4,fridge),0). h(outagent(wallet4),0).
h(in(charger4,cabinet),0). h(outagent(charger4),0).
h(on(lamp4,bookshelf),0). h(outagent(lamp4),0).
h(on(candle4,shelf),0). h(outagent(candle4),0).
h(in(vase4,drawer),0). h(outagent(vase4),0).
h(on(toy4,coffee_table),0). h(outagent(toy4),0).
h(on(ball4,nightstand),0). h(outagent(ball4),0).
h(on(sponge4,shoe_rack),0). h(outagent(sponge4),0).
h(on(soap4,sink),0). h(outagent(soap4),0).
h(in(cup5,wardrobe),0). h(outagent(cup5),0).
h(on(mug5,sofa),0). h(outagent(mug5),0).
h(on(plate5,shoe_rack),0). h(outagent(plate5),0).
h(on(bowl5,nightstand),0). h(outagent(bowl5),0).
h(on(book5,sideboard),0). h(outagent(book5),0).
h(in(pen5,wardrobe),0). h(outagent(pen5),0).
h(on(remote5,dresser),0). h(outagent(remote5),0).
h(on(phone5,shoe_rack),0). h(outagent(phone5),0).
h(on(glass5,stove),0). h(outagent(glass5),0).
h(in(spoon5,cupboard),0). h(outagent(spoon5),0).
h(in(fork5,drawer),0). h(outagent(fork5),0).
h(on(knife5,washbasin),0). h(outagent(knife5),0).
h(on(towel5,coffee_table),0). h(outagent(towel5),0).
h(on(sock5,sink),0). h(outagent(sock5),0).
h(on(shirt5,tv_stand),0). h(outagent(shirt5),0).
h(on(apple5,sink),0). h(outagent(apple5),0).
h(on(banana5,bed),0). h(outagent(banana5),0).
h(on(bottle5,dresser),0). h(outagent(bottle5),0).
h(on(can5,sofa),0). h(outagent(can5),0).
h(in(box5,drawer),0). h(outagent(box5),0).
h(on(keys5,bookshelf),0). h(outagent(keys5),0).
h(on(wallet5,tv_stand),0). h(outagent(wallet5),0).
h(in(charger5,fridge),0). h(outagent(charger5),0).
h(in(lamp5,cupboard),0). h(outagent(lamp5),0).
h(in(candle5,fridge),0). h(outagent(candle5),0).
h(on(vase5,desk),0). h(outagent(vase5),0).
h(on(toy5,nightstand),0). h(outagent(toy5),0).
h(in(ball5,cupboard),0). h(outagent(ball5),0).
h(on(sponge5,dresser),0). h(outagent(sponge5),0).
h(on(soap5,sofa),0). h(outagent(soap5),0).
h(on(cup6,coffee_table),0). h(outagent(cup6),0).
h(on(mug6,washbasin),0). h(outagent(mug6),0).
h(on(plate6,bookshelf),0). h(outagent(plate6),0).
h(on(bowl6,shelf),0). h(outagent(bowl6),0).
h(on(book6,washbasin),0). h(outagent(book6),0).
h(on(pen6,bookshelf),0). h(outagent(pen6),0).
h(on(remote6,dining_table),0). h(outagent(remote6),0).
h(on(phone6,bed),0). h(outagent(phone6),0).
h(on(glass6,dresser),0). h(outagent(glass6),0).
h(in(spoon6,wardrobe),0). h(outagent(spoon6),0).
h(in(fork6,fridge),0). h(outagent(fork6),0).
h(on(knife6,coffee_table),0). h(outagent(knife6),0).
h(on(towel6,shelf),0). h(outagent(towel6),0).
h(on(sock6,tv_stand),0). h(outagent(sock6),0).
h(in(shirt6,fridge),0). h(outagent(shirt6),0).
h(on(apple6,tv_stand),0). h(outagent(apple6),0).
h(in(banana6,drawer),0). h(outagent(banana6),0).
h(in(bottle6,cabinet),0). h(outagent(bottle6),0).
h(on(can6,desk),0). h(outagent(can6),0).
h(in(box6,wardrobe),0). h(outagent(box6),0).
h(on(keys6,bookshelf),0). h(outagent(keys6),0).
h(on(wallet6,bookshelf),0). h(outagent(wallet6),0).
h(in(charger6,wardrobe),0). h(outagent(charger6),0).
h(on(lamp6,counter),0). h(outagent(lamp6),0).
h(on(candle6,sofa),0). h(outagent(candle6),0).
h(on(vase6,shelf),0). h(outagent(vase6),0).
h(on(toy6,shelf),0). h(outagent(toy6),0).
h(on(ball6,desk),0). h(outagent(ball6),0).
h(in(sponge6,wardrobe),0). h(outagent(sponge6),0).
h(on(soap6,washbasin),0). h(outagent(soap6),0).
h(on(cup7,dresser),0). h(outagent(cup7),0).
h(on(mug7,dining_table),0). h(outagent(mug7),0).
h(on(plate7,console),0). h(outagent(plate7),0).
h(on(bowl7,stove),0). h(outagent(bowl7),0).
h(on(book7,tv_stand),0). h(outagent(book7),0).
h(on(pen7,bookshelf),0). h(outagent(pen7),0).
h(in(remote7,cupboard),0). h(outagent(remote7),0).
h(on(phone7,shoe_rack),0). h(outagent(phone7),0).
h(on(glass7,tv_stand),0). h(outagent(glass7),0).
h(on(spoon7,coffee_table),0). h(outagent(spoon7),0).
h(in(fork7,wardrobe),0). h(outagent(fork7),0).
h(on(knife7,sideboard),0). h(outagent(knife7),0).
h(on(towel7,washbasin),0). h(outagent(towel7),0).
h(on(sock7,shoe_rack),0). h(outagent(sock7),0).
h(on(shirt7,dresser),0). h(outagent(shirt7),0).
h(in(apple7,cabinet),0). h(outagent(apple7),0).
h(in(banana7,cabinet),0). h(outagent(banana7),0).
h(on(bottle7,console),0). h(outagent(bottle7),0).
h(on(can7,sink),0). h(outagent(can7),0).
h(on(box7,bed),0). h(outagent(box7),0).
