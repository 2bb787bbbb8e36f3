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

% ---- costs: among the shortest plans, the one with the least hand work -----------------------
% action_cost(A,W) (0 to 15; see domains/README.md): each use of the hand risks a drop or a miss
% and takes the arm most of a minute; driving is cheap. (Popcorn from the table: open the oven
% first, then carry the cup straight in, rather than put the cup down on the counter and grasp it
% again, a plan as short.) The executive adds what it learns of each skill's failures.
action_cost(grasp(O), 2)     :- object(O).
action_cost(place(O,P), 2)   :- object(O), place(P).
action_cost(put_in(O,V), 2)  :- object(O), oven(V).
action_cost(take_out(O,V), 2) :- object(O), oven(V).
action_cost(open(V), 1)      :- oven(V).
action_cost(close(V), 1)     :- oven(V).
action_cost(press(B), 1)     :- button(B,_).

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
% the oven heats only with food inside (a press of an empty oven's button does nothing)
:- h(heating(V), t), oven(V), not h(in(O,V), t) : food(F,O).

% ---- goal ---------------------------------------------------------------------------------------
#external query(t).
:- query(t), goal(F), not h(F, t).

% ---- redundant constraints (speed only; they remove no shortest plan) -----------------------
% Nothing below changes which plans are shortest: (1) states only what the rules above already
% imply, (2) prunes only states from which the goals cannot be reached within the steps left.
% They make the solver fail sooner on horizons that are too short, which pays for their
% grounding only on long plans: they are grounded from horizon rc_from on (then for every step
% so far), so plans shorter than that cost what they cost without them. bench/planning.py
% measures each (it drops a subsection by its "% -- (n)" line to switch it off).
#program base.
rc_from(12).
#program check(t).
rc_at(T,t) :- rc_from(t), T = 0..t.     % rc_at(T,t): check(t) defines the atoms of step T
rc_at(t,t) :- rc_from(F), t > F.

% -- (1) state invariants --------------------------------------------------------------------
% Inductive invariants: no action breaks them, so they hold at every step if they hold at 0.
% (Written "if it holds at 0": a perceived state that breaks one still gets plans as before.)
#program check(t).
rc_bad(held2,T) :- rc_at(T,t), h(inagent(O),T), h(inagent(Q),T), O < Q.       % one gripper
rc_bad(full(V),T) :- rc_at(T,t), cap(V,N), #count { O : h(in(O,V),T) } > N.    % oven capacity
rc_bad(nowhere(O),T) :- rc_at(T,t), object(O), not h(inagent(O),T),           % every object is
                        not h(on(O,P),T) : place(P); not h(in(O,V),T) : oven(V).  % somewhere
rc_bad(twice(O),T) :- rc_at(T,t), h(in(O,V),T), h(in(O,W),T), V < W.
:- rc_at(T,t), T > 0, rc_bad(B,T), not rc_bad(B,0).

% -- (2) lower bound on the steps still needed -----------------------------------------------
% rc_need(T,O,A,W): after step T the plan must still contain W actions A for object O, and no
% action can meet two rc_need atoms. Their sum is an admissible bound on the steps still needed
% from the state at T: a state whose bound exceeds the steps left to the horizon has no plan
% (as A* prunes a node whose f = g + h exceeds the cost bound). Counted per object O that holds
% food F of its own, with a goal cooked(F) ("raw") or a goal on(O,P) ("home"):
%  - raw: wait; put_in, close and press if O is not inside (else press unless heating, close if
%    the door is open); grasp if O stands on a place; a navigate carrying O to an oven's place
%    if it is elsewhere; with a home: open after the heating, take_out, place, and a navigate
%    carrying O home if home is not an oven's place. With capacity 1, O is inside alone from
%    its put_in to its take_out: the close, press, wait and open in between are O's own.
%  - home, not raw, not home yet: place (grasp and a navigate too, if on another place); a
%    navigate carrying O home if it is held or inside elsewhere; take_out if inside (and open
%    if the door is closed).
%  - one open before the first put_in when every oven is closed and empty.
% A navigate carries one object only, as the robot holds at most one (grasp and take_out need
% an empty gripper): the bound is off in a state where two are held, or two share an oven, and
% for ovens of capacity > 1 or without a place.
#program base.
rc_oven_place(P) :- located(V,P).
rc_off :- cap(V,N), N > 1.
rc_off :- oven(V), not located(V,_).
rc_shared(F) :- food(F,O), food(F,Q), O != Q.
rc_food(O,F) :- food(F,O), not rc_shared(F).
rc_home(O,P) :- goal(on(O,P)), rc_food(O,_), place(P).
rc_homed(O) :- rc_home(O,_).
rc_far(O) :- rc_home(O,P), not rc_oven_place(P).
#program check(t).
rc_off(T) :- rc_at(T,t), h(inagent(O),T), h(inagent(Q),T), O < Q.
rc_off(T) :- rc_at(T,t), h(in(O,V),T), h(in(Q,V),T), O < Q.
rc_raw(O,T) :- rc_at(T,t), rc_food(O,F), goal(cooked(F)), not h(cooked(F),T).
rc_in(O,T) :- rc_at(T,t), h(in(O,V),T).
rc_at_oven(O,T) :- rc_at(T,t), rc_food(O,_), h(on(O,P),T), rc_oven_place(P).
rc_at_oven(O,T) :- rc_at(T,t), rc_food(O,_), h(inagent(O),T), h(robot_at(P),T), rc_oven_place(P).
rc_need(T,O,wait,1) :- rc_at(T,t), rc_raw(O,T).
rc_need(T,O,put_in_close_press,3) :- rc_at(T,t), rc_raw(O,T), not rc_in(O,T).
rc_need(T,O,press,1) :- rc_at(T,t), rc_raw(O,T), h(in(O,V),T), not h(heating(V),T).
rc_need(T,O,close,1) :- rc_at(T,t), rc_raw(O,T), h(in(O,V),T), h(door_open(V),T).
rc_need(T,O,grasp,1) :- rc_at(T,t), rc_raw(O,T), h(on(O,P),T).
rc_need(T,O,carry,1) :- rc_at(T,t), rc_raw(O,T), not rc_in(O,T), not rc_at_oven(O,T).
rc_need(T,O,open_take_out_place,3) :- rc_at(T,t), rc_raw(O,T), rc_homed(O).
rc_need(T,O,carry_home,1) :- rc_at(T,t), rc_raw(O,T), rc_far(O).
rc_away(O,T) :- rc_at(T,t), rc_home(O,P), not h(on(O,P),T), not rc_raw(O,T).
rc_need(T,O,grasp_place_carry,3) :- rc_at(T,t), rc_away(O,T), h(on(O,P),T).
rc_need(T,O,place,1) :- rc_at(T,t), rc_away(O,T), not h(on(O,P),T) : place(P).
rc_need(T,O,carry_home,1) :- rc_at(T,t), rc_away(O,T), h(inagent(O),T), h(robot_at(P),T), not rc_home(O,P).
rc_need(T,O,take_out,1) :- rc_at(T,t), rc_away(O,T), rc_in(O,T).
rc_need(T,O,open,1) :- rc_at(T,t), rc_away(O,T), h(in(O,V),T), h(door_close(V),T).
rc_need(T,O,carry_home,1) :- rc_at(T,t), rc_away(O,T), h(in(O,V),T), located(V,P), not rc_home(O,P).
rc_need(T,first,open,1) :- rc_at(T,t), rc_raw(O,T), not rc_in(O,T),
                           not h(door_open(V),T) : oven(V); not rc_in(Q,T) : object(Q).
:- query(t), rc_from(F), t >= F, T = 0..t-1, not rc_off, not rc_off(T),
   #sum { W,O,A : rc_need(T,O,A,W) } > t - T.
