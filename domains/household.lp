% household.lp -- fetch and deliver in a flat of rooms joined by doors (paper, Section 1 and 4.3.2:
% "grasp the coffee from the dining table for me", "don't enter the bedroom").
%
% Static predicates (from the instance):
%   room(R)                 a room;  place(P,R): place P (a table, a shelf, the sofa) is in room R
%   door(D,R1,R2)           door D joins rooms R1 and R2 (either way)
%   object(O)               a graspable object
%   container(C,P)          a container (the fridge) with a door, standing at place P
%   user_at(P)              the user waits at place P (deliveries are handed over there)
% Fluents h(F,T):
%   robot_in(R), robot_at(P)      where the robot is (room, and place within it)
%   door_open(D), door_closed(D)  a door between rooms
%   on(O,P), in(O,C)              where an object is;  inagent(O) / outagent(O): held or not
%   opened(C), shut(C)            a container's door
%   delivered(O)                  the user holds O
% Actions occurs(A,T): move(R) (to an adjacent room), navigate(P) (within the room), open_door(D),
%   grasp(O), place(O,P), open(C), close(C), take_out(O,C), handover(O).
%
% Run standalone:  python -m kejia_bt.iclingo domains/household.lp domains/instances/coffee.lp

#include <incmode>.

#program base.
#show.  % standalone runs print the plan only
% ---- vocabulary ------------------------------------------------------------------------------
adjacent(R1,R2,D) :- door(D,R1,R2).
adjacent(R2,R1,D) :- door(D,R1,R2).
place(P) :- place(P,_).
#defined container/2.
#defined user_at/1.
container(C) :- container(C,_).

action(move(R))       :- room(R).
action(navigate(P))   :- place(P).
action(open_door(D))  :- door(D,_,_).
action(grasp(O))      :- object(O).
action(place(O,P))    :- object(O), place(P).
action(open(C))       :- container(C).
action(close(C))      :- container(C).
action(take_out(O,C)) :- object(O), container(C).
action(handover(O))   :- object(O).

fluent(robot_in(R))     :- room(R).
fluent(robot_at(P))     :- place(P).
fluent(door_open(D))    :- door(D,_,_).
fluent(door_closed(D))  :- door(D,_,_).
fluent(on(O,P))         :- object(O), place(P).
fluent(in(O,C))         :- object(O), container(C).
fluent(inagent(O))      :- object(O).
fluent(outagent(O))     :- object(O).
fluent(opened(C))       :- container(C).
fluent(shut(C))         :- container(C).
fluent(delivered(O))    :- object(O).

% The robot sees where it is, doors, containers and objects; it cannot see into a shut fridge.
hidden(in(O,C)) :- object(O), container(C).
observable(F) :- fluent(F), not hidden(F).

#program step(t).
{ occurs(A,t) : action(A) } 1.
#show occurs(A,t) : occurs(A,t).

% ---- effects ----------------------------------------------------------------------------------
h(robot_in(R), t) :- occurs(move(R), t).
h(robot_at(P), t) :- occurs(navigate(P), t).
h(door_open(D), t) :- occurs(open_door(D), t).
h(inagent(O), t) :- occurs(grasp(O), t).
h(inagent(O), t) :- occurs(take_out(O,C), t).
h(on(O,P), t) :- occurs(place(O,P), t).
h(outagent(O), t) :- occurs(place(O,P), t).
h(opened(C), t) :- occurs(open(C), t).
h(shut(C), t) :- occurs(close(C), t).
h(delivered(O), t) :- occurs(handover(O), t).
h(outagent(O), t) :- occurs(handover(O), t).

% ---- conditions -------------------------------------------------------------------------------
gripper_full(t-1) :- h(inagent(O), t-1).
% move: into an adjacent room through an open door.
:- occurs(move(R), t), not adjacent(Q,R,_) : h(robot_in(Q), t-1).
:- occurs(move(R), t), h(robot_in(Q), t-1), adjacent(Q,R,D), not h(door_open(D), t-1),
   not h(door_open(E), t-1) : adjacent(Q,R,E), E != D.
% navigate: to a place in the robot's room, not where it already is.
:- occurs(navigate(P), t), place(P,R), not h(robot_in(R), t-1).
:- occurs(navigate(P), t), h(robot_at(P), t-1).
% open_door: standing in a room the door joins, with the door closed.
:- occurs(open_door(D), t), not h(door_closed(D), t-1).
:- occurs(open_door(D), t), door(D,R1,R2), not h(robot_in(R1), t-1), not h(robot_in(R2), t-1).
% grasp: the object is where the robot stands; the gripper is empty.
:- occurs(grasp(O), t), not h(on(O,P), t-1) : h(robot_at(P), t-1).
:- occurs(grasp(O), t), gripper_full(t-1).
% place: holding it, standing there.
:- occurs(place(O,P), t), not h(inagent(O), t-1).
:- occurs(place(O,P), t), not h(robot_at(P), t-1).
% open / close a container: at its place, gripper empty.
:- occurs(open(C), t), not h(shut(C), t-1).
:- occurs(close(C), t), not h(opened(C), t-1).
:- occurs(open(C), t), container(C,P), not h(robot_at(P), t-1).
:- occurs(close(C), t), container(C,P), not h(robot_at(P), t-1).
:- occurs(open(C), t), gripper_full(t-1).
:- occurs(close(C), t), gripper_full(t-1).
% take_out: from an open container, at its place, gripper empty.
:- occurs(take_out(O,C), t), not h(in(O,C), t-1).
:- occurs(take_out(O,C), t), not h(opened(C), t-1).
:- occurs(take_out(O,C), t), container(C,P), not h(robot_at(P), t-1).
:- occurs(take_out(O,C), t), gripper_full(t-1).
% handover: holding it, at the user.
:- occurs(handover(O), t), not h(inagent(O), t-1).
:- occurs(handover(O), t), user_at(P), not h(robot_at(P), t-1).

% ---- inertia ----------------------------------------------------------------------------------
moved_room(t) :- occurs(move(_), t).
moved_place(t) :- occurs(navigate(_), t).
h(robot_in(R), t) :- h(robot_in(R), t-1), not moved_room(t).
h(robot_at(P), t) :- h(robot_at(P), t-1), not moved_room(t), not moved_place(t).
h(door_open(D), t) :- h(door_open(D), t-1).
h(door_closed(D), t) :- h(door_closed(D), t-1), not occurs(open_door(D), t).
h(on(O,P), t) :- h(on(O,P), t-1), not occurs(grasp(O), t).
h(in(O,C), t) :- h(in(O,C), t-1), not occurs(take_out(O,C), t).
h(inagent(O), t) :- h(inagent(O), t-1), not occurs(place(O,P), t) : place(P);
                    not occurs(handover(O), t).
h(outagent(O), t) :- h(outagent(O), t-1), not occurs(grasp(O), t),
                     not occurs(take_out(O,C), t) : container(C).
h(opened(C), t) :- h(opened(C), t-1), not occurs(close(C), t).
h(shut(C), t) :- h(shut(C), t-1), not occurs(open(C), t).
h(delivered(O), t) :- h(delivered(O), t-1).

#program check(t).
% ---- state integrity --------------------------------------------------------------------------
:- h(inagent(O), t), h(outagent(O), t).
:- object(O), not h(inagent(O), t), not h(outagent(O), t).
:- h(door_open(D), t), h(door_closed(D), t).
:- door(D,_,_), not h(door_open(D), t), not h(door_closed(D), t).
:- h(opened(C), t), h(shut(C), t).
:- h(inagent(O), t), h(on(O,P), t).
:- h(on(O,P), t), h(on(O,Q), t), P < Q.
:- h(robot_in(R), t), h(robot_in(Q), t), R < Q.
:- h(robot_at(P), t), place(P,R), not h(robot_in(R), t).
:- h(robot_at(P), t), h(robot_at(Q), t), P < Q.
:- h(on(O,P), t), h(in(O,C), t).
:- h(in(O,C), t), h(in(O,D), t), C < D.
:- h(inagent(O), t), h(in(O,C), t).
:- h(delivered(O), t), h(on(O,P), t).
:- h(delivered(O), t), h(in(O,C), t).
:- h(delivered(O), t), h(inagent(O), t).
:- container(C), not h(opened(C), t), not h(shut(C), t).

% ---- goal ---------------------------------------------------------------------------------------
#external query(t).
:- query(t), goal(F), not h(F, t).
