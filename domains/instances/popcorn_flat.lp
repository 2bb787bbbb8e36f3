% popcorn_flat.lp -- the popcorn case study in the whole simulated flat: the kitchen and, behind
% the doorway, the bedroom (a place the robot can be sent to, or told to keep out of).
#include "popcorn.lp".
place(bedroom).
