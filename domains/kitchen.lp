% kitchen.lp -- the popcorn case study of the KeJia paper (Section 5, Fig. 2, Section 7.3).
%
% Static predicates (from the instance):
%   place(P)          a place the robot can drive to (table, counter in front of the oven, ...)
%   object(O)         a graspable object (the cup of corn, distractors)
%   oven(V)           a microwave oven;  located(V,P): the oven stands at place P
%   button(B,V)       B is the heat button of oven V
%   food(F,O)         food F is in the container object O (corn in the cup)
%   capacity(V,N)     oven V holds at most N objects (default 1)
% Fluents h(F,T):
%   robot_at(P)       the robot stands at place P
%   on(O,P)           object O stands on place P
%   in(O,V)           object O is inside oven V
%   inagent(O)        the robot holds O in its gripper;   outagent(O): it does not
%   door_open(V)      the oven's door is open;             door_close(V): it is closed
%   heating(V)        the oven is heating (its display shows it)
%   cooked(F)         food F is cooked (corn has become popcorn)
% Actions occurs(A,T): navigate(P), grasp(O), place(O,P), open(V), close(V),
%   put_in(O,V), take_out(O,V), press(B), wait(V).
% Time: an action occurring at step t changes the state at t-1 into the state at t.
%
% Run standalone:  python -m kejia_bt.iclingo domains/kitchen.lp domains/instances/popcorn.lp

#include <incmode>.

#program base.
#show.  % standalone runs print the plan only
% ---- vocabulary ------------------------------------------------------------------------------
action(navigate(P))  :- place(P).
action(grasp(O))     :- object(O).
action(place(O,P))   :- object(O), place(P).
action(open(V))      :- oven(V).
action(close(V))     :- oven(V).
action(put_in(O,V))  :- object(O), oven(V).
action(take_out(O,V)) :- object(O), oven(V).
action(press(B))     :- button(B,_).
action(wait(V))      :- oven(V).

fluent(robot_at(P))  :- place(P).
fluent(on(O,P))      :- object(O), place(P).
fluent(in(O,V))      :- object(O), oven(V).
fluent(inagent(O))   :- object(O).
fluent(outagent(O))  :- object(O).
fluent(door_open(V)) :- oven(V).
fluent(door_close(V)) :- oven(V).
fluent(heating(V))   :- oven(V).
fluent(cooked(F))    :- food(F,_).

% Perception reports all of them: poses from the head camera, the door's angle, the display,
% the gripper's fingers. (cooked/1 is read from the display showing "done".)
observable(F) :- fluent(F).

#defined capacity/2.
cap(V,N) :- oven(V), capacity(V,N).
cap(V,1) :- oven(V), not capacity(V,_).
at_oven(V,P) :- located(V,P).

#program step(t).
% ---- choice: at most one action per step ----------------------------------------------------
{ occurs(A,t) : action(A) } 1.
#show occurs(A,t) : occurs(A,t).

% ---- effects ----------------------------------------------------------------------------------
h(door_open(A), t) :- occurs(open(A), t), oven(A).
h(door_close(A), t) :- occurs(close(A), t), oven(A).
h(robot_at(P), t) :- occurs(navigate(P), t).
h(inagent(O), t) :- occurs(grasp(O), t).
h(inagent(O), t) :- occurs(take_out(O,V), t).
h(on(O,P), t) :- occurs(place(O,P), t).
h(outagent(O), t) :- occurs(place(O,P), t).
h(in(O,V), t) :- occurs(put_in(O,V), t).
h(outagent(O), t) :- occurs(put_in(O,V), t).
h(heating(V), t) :- occurs(press(B), t), button(B,V).
h(cooked(F), t) :- occurs(wait(V), t), h(in(O,V), t-1), food(F,O).

% ---- conditions -------------------------------------------------------------------------------
% open (Fig. 2): the door must be closed and the gripper empty.
:- occurs(open(A), t), oven(A), not h(door_close(A), t-1).
:- occurs(open(A), t), oven(A), not h(outagent(B), t-1), object(B).
:- occurs(open(A), t), not h(robot_at(P), t-1), at_oven(A,P).
% close: the door must be open and the gripper empty.
:- occurs(close(A), t), not h(door_open(A), t-1).
:- occurs(close(A), t), not h(outagent(B), t-1), object(B).
:- occurs(close(A), t), not h(robot_at(P), t-1), at_oven(A,P).
% navigate: to another place.
:- occurs(navigate(P), t), h(robot_at(P), t-1).
% grasp: the object stands where the robot is, and the gripper is empty.
:- occurs(grasp(O), t), not h(on(O,P), t-1) : place(P), h(robot_at(P), t-1).
:- occurs(grasp(O), t), not h(outagent(B), t-1), object(B).
% place: the robot holds the object and stands at the place.
:- occurs(place(O,P), t), not h(inagent(O), t-1).
:- occurs(place(O,P), t), not h(robot_at(P), t-1).
% put_in: holding the object, at the oven, door open, room inside.
:- occurs(put_in(O,V), t), not h(inagent(O), t-1).
:- occurs(put_in(O,V), t), not h(door_open(V), t-1).
:- occurs(put_in(O,V), t), not h(robot_at(P), t-1), at_oven(V,P).
:- occurs(put_in(O,V), t), cap(V,N), #count { X : h(in(X,V), t-1) } >= N.
% take_out: the object is inside, the door open, the gripper empty.
:- occurs(take_out(O,V), t), not h(in(O,V), t-1).
:- occurs(take_out(O,V), t), not h(door_open(V), t-1).
:- occurs(take_out(O,V), t), not h(outagent(B), t-1), object(B).
:- occurs(take_out(O,V), t), not h(robot_at(P), t-1), at_oven(V,P).
% press: at the oven, door closed, gripper empty, not yet heating.
:- occurs(press(B), t), button(B,V), not h(door_close(V), t-1).
:- occurs(press(B), t), button(B,V), not h(robot_at(P), t-1), at_oven(V,P).
:- occurs(press(B), t), not h(outagent(O), t-1), object(O).
:- occurs(press(B), t), button(B,V), h(heating(V), t-1).
% wait: until the heating is done.
:- occurs(wait(V), t), not h(heating(V), t-1).

% ---- inertia ----------------------------------------------------------------------------------
h(door_close(A), t) :- h(door_close(A), t-1), not occurs(open(A), t), oven(A).
h(door_open(A), t) :- h(door_open(A), t-1), not occurs(close(A), t), oven(A).
h(robot_at(P), t) :- h(robot_at(P), t-1), not occurs(navigate(Q), t) : place(Q).
h(on(O,P), t) :- h(on(O,P), t-1), not occurs(grasp(O), t).
h(in(O,V), t) :- h(in(O,V), t-1), not occurs(take_out(O,V), t).
h(inagent(O), t) :- h(inagent(O), t-1), not occurs(place(O,P), t) : place(P);
                    not occurs(put_in(O,V), t) : oven(V).
h(outagent(O), t) :- h(outagent(O), t-1), not occurs(grasp(O), t),
                     not occurs(take_out(O,V), t) : oven(V).
h(heating(V), t) :- h(heating(V), t-1), not occurs(wait(V), t), not occurs(open(V), t).
h(cooked(F), t) :- h(cooked(F), t-1).

#program check(t).
% ---- state integrity (hold at every step, the initial state included) -------------------------
:- h(inagent(O), t), h(outagent(O), t).
:- object(O), not h(inagent(O), t), not h(outagent(O), t).
:- h(door_open(V), t), h(door_close(V), t).
:- oven(V), not h(door_open(V), t), not h(door_close(V), t).
:- h(inagent(O), t), h(on(O,P), t).
:- h(inagent(O), t), h(in(O,V), t).
:- h(on(O,P), t), h(in(O,V), t).
:- h(on(O,P), t), h(on(O,Q), t), P < Q.
:- h(robot_at(P), t), h(robot_at(Q), t), P < Q.
:- #count { P : h(robot_at(P), t) } = 0.
:- h(heating(V), t), h(door_open(V), t).

% ---- goal ---------------------------------------------------------------------------------------
#external query(t).
:- query(t), goal(F), not h(F, t).
