"""The grammar of the command language: an NLTK feature grammar with lambda-calculus semantics.

The core grammar below is the domain-independent part of English that commands use: clauses
(imperatives, "don't ...", "keep ... closed", copular facts, "I want ..."), their conjunction
and sequencing, noun phrases (determiners, adjectives, prepositional modifiers, coordination,
pronouns), prepositions and polite forms. Each production has one meaning, its ``SEM`` feature,
a term of ``nltk.sem``; the meaning of a sentence is composed by application (and beta
reduction) from the meanings of its parts. The words of the domain come from its lexicon
(:mod:`kejia_bt.nlu.lexicon`) as lexical productions: nouns ``N[SEM=<\\x.n_cup(x)>]``,
adjectives, verbs ``V[SUB=np_pp, PREP=in, SEM=<\\x y.a_put_in(x,y)>]``.

The logical forms (interpreted by :mod:`kejia_bt.nlu.semantics`)::

    seq(A,B)               a command of two clauses, in order
    do(T)  forbid(T)       a task; a task that must never be done ("don't", "never", "without")
    always(S)  always(-S)  a state that must hold (must not hold) at every step
    fact(S)                a state the user reports ("the coffee is on the dining table")
    want(NP)               "I want the coffee": the lexicon's desire verb for the thing's type
    a_VERB(x[,y])          a verb meaning of the lexicon;  ben(T): T for the user ("for me")
    achieve(S)             a state to bring about ("make sure the fridge is closed")
    s_STATE(x)  loc_P(x,y) a state adjective; a relation named by a preposition class
    the(P) indef(P) every(P)   definite, indefinite and universal descriptions (P: \\x.n_cup(x) & ...)
    pro_it  pro_them  anything  you   pronouns, "anything", the robot
    group(A,B)             "the cup and the pen"
"""

from __future__ import annotations

import itertools
import re
import unicodedata
from dataclasses import dataclass

from nltk.featstruct import Variable as FVariable
from nltk.grammar import CFG, TYPE, FeatureGrammar, Nonterminal, Production
from nltk.parse.chart import BottomUpLeftCornerChartParser, LeafEdge
from nltk.parse.earleychart import EarleyChartParser

from kejia_bt.nlu.lexicon import PREPOSITIONS, World, gerund

# Optional symbols are written with a trailing "?" (``Pre?``) and expanded into every variant.
# A rule marked "~ " is for typed commands only, one marked "= " for spoken ones only: the
# recogniser's finite-state grammar (kejia_bt/nlu/speech.py) grows with every optional part, and
# these forms made it ten times larger (minutes per utterance) for commands rarely spoken so.
CORE_GRAMMAR = r"""
% start S
S[SEM=?c] -> Cmd[SEM=?c]
Cmd[SEM=?a] -> Unit[SEM=?a]
Cmd[SEM=<seq(?a,?b)>] -> Unit[SEM=?a] Conj Cmd[SEM=?b]
Unit[SEM=?a] -> CL[SEM=?a]
Unit[SEM=<seq(?a,?b)>] -> CL[SEM=?a] ','? CLT[SEM=?b]
~ Unit[SEM=<after(?a,?b)>] -> CL[SEM=?a] ','? CLA[SEM=?b]
~ Unit[SEM=<seq(?b,?a)>] -> CLA[SEM=?b] ',' CL[SEM=?a]
~ Unit[SEM=<seq(?a,?b)>] -> CL[SEM=?a] ','? CLB[SEM=?b]

Conj -> ','? ConjW
Conj -> ',' | ';' | '.'
ConjW -> 'and' | 'then' | 'and' 'then' | 'but' | 'and' 'also' | 'also' | 'after' 'that' | 'and' 'after' 'that'
ConjW -> 'afterwards' | 'and' 'afterwards' | 'next' | 'and' 'next' | 'but' 'also' | 'and' 'finally' | 'finally' | 'plus'

# ---- clauses --------------------------------------------------------------------------------
CL[SEM=<do(?t)>] -> Pre? Task[SEM=?t] Post?
CL[SEM=<forbid(?t)>] -> Pre? Neg Task[SEM=?t] Post?
CL[SEM=<forbid(?t)>] -> Pre? Avoid TaskIng[SEM=?t] Post?
~ CL[SEM=<always(-loc_in(you,?y))>] -> Pre? Avoid NP[SEM=?y] Post?
~ CL[SEM=<forbid_if(?t,?c)>] -> Pre? Neg Task[SEM=?t] Cond[SEM=?c] Post?
~ CL[SEM=<forbid_if(?t,?c)>] -> Cond[SEM=?c] ',' Pre? Neg Task[SEM=?t] Post?
~ CL[SEM=<always_if(?p(?x),?c)>] -> Pre? 'always'? Keep NP[SEM=?x] Pred[SEM=?p] Cond[SEM=?c] Post?
~ CL[SEM=<always_if(-?p(?x),?c)>] -> Pre? Neg Keep NP[SEM=?x] Pred[SEM=?p] Cond[SEM=?c] Post?
~ CLT[SEM=<do(?t)>] -> During 'you' Task[SEM=?t]
CLA[SEM=<do(?t)>] -> After 'you' Task[SEM=?t]
CLA[SEM=<do(?t)>] -> After TaskIng[SEM=?t]
CLB[SEM=<do(?t)>] -> 'before' 'you' Task[SEM=?t]
CLB[SEM=<do(?t)>] -> 'before' TaskIng[SEM=?t]
CLT[SEM=<forbid(?t)>] -> 'without' TaskIng[SEM=?t] Post?
CLT[SEM=<forbid(?t)>] -> 'but' 'without' TaskIng[SEM=?t] Post?
CL[SEM=<always(?p(?x))>] -> Pre? 'always'? Keep NP[SEM=?x] Pred[SEM=?p] Post?
CL[SEM=<always(-?p(?x))>] -> Pre? Neg Keep NP[SEM=?x] Pred[SEM=?p] Post?
CL[SEM=<always(?p(you))>] -> Pre? 'always'? Stay Pred[SEM=?p] Post?
CL[SEM=<always(-loc_in(you,?y))>] -> Pre? 'always'? StayOut NP[SEM=?y] Post?
CL[SEM=<always(?p(?x))>] -> NP[SEM=?x] Modal 'always' 'be' Pred[SEM=?p] Post?
CL[SEM=<always(?p(?x))>] -> NP[SEM=?x] Modal 'always'? Stay Pred[SEM=?p] Post?
CL[SEM=<always(-?p(?x))>] -> NP[SEM=?x] ModalNot 'be' Pred[SEM=?p] Post?
CL[SEM=<always(-?p(?x))>] -> Pre? 'never' 'let' NP[SEM=?x] 'be'? Pred[SEM=?p] Post?
~ CL[SEM=<fact(?p(?x))>] -> NP[SEM=?x, NUM=?n] Cop[NUM=?n] Still? Pred[SEM=?p] Still?
~ CL[SEM=<fact(?p(?x))>] -> 'there' Cop[NUM=?n] NP[SEM=?x, NUM=?n] Pred[SEM=?p] Still?
~ CL[SEM=<fact(?p(you))>] -> You Still? Pred[SEM=?p] Still?
= CL[SEM=<fact(?p(?x))>] -> NP[SEM=?x, NUM=?n] Cop[NUM=?n] 'now'? Pred[SEM=?p]
= CL[SEM=<fact(?p(?x))>] -> 'there' Cop[NUM=?n] NP[SEM=?x, NUM=?n] Pred[SEM=?p]
= CL[SEM=<fact(?p(you))>] -> You Pred[SEM=?p]
~ CL[SEM=<fact(doing(?v))>] -> You Still? VP[SEM=?v, FORM=ing] Still?
CL[SEM=<do(achieve(?p(?x)))>] -> Pre? NP[SEM=?x] Modal 'be' Pred[SEM=?p] Post?
CL[SEM=<do(achieve(?p(?x)))>] -> Pre? IWant NP[SEM=?x] Pred[SEM=?p] Post?
CL[SEM=<do(want(?x))>] -> Pre? IWant NP[SEM=?x] Post?

Task[SEM=?v] -> VP[SEM=?v, FORM=base]
Task[SEM=<ben(?v)>] -> VP[SEM=?v, FORM=base] Ben
~ Task[SEM=<via(?v,?y)>] -> VP[SEM=?v, FORM=base] Via NP[SEM=?y]
~ Task[SEM=<except(?v,?x)>] -> VP[SEM=?v, FORM=base] But NP[SEM=?x]
Task[SEM=<achieve(?p(?x))>] -> 'make' 'sure' 'that'? NP[SEM=?x, NUM=?n] Cop[NUM=?n] Pred[SEM=?p]
TaskIng[SEM=?v] -> VP[SEM=?v, FORM=ing]
TaskIng[SEM=<ben(?v)>] -> VP[SEM=?v, FORM=ing] Ben

Pre -> Addr
Pre -> Addr? Polite
~ Pre -> Addr? Polite? Adv
Addr -> 'robot' ','? | 'kejia' ','? | 'hey' 'robot' ','? | 'hey' 'kejia' ','?
Polite -> 'please' | 'kindly' | 'first' | 'now' | 'go' 'and' | 'please' 'go' 'and'
Polite -> Ask 'please'? | 'please' Ask
Polite -> 'i' 'want' 'you' 'to' | 'i' 'need' 'you' 'to' | 'i' 'would' 'like' 'you' 'to' | "i'd" 'like' 'you' 'to'
Polite -> 'first' 'please' | 'now' 'please' | 'please' 'first'
Ask -> 'could' 'you' | 'can' 'you' | 'would' 'you' | 'will' 'you'
Post -> ','? 'please' | 'now' | ','? 'thanks' | ','? 'thank' 'you' | 'first' | 'again'
~ Post -> Adv | Adv ','? 'please' | ','? Done | ','? Done ','? 'please'
Adv -> 'right' 'away' | 'right' 'now' | 'immediately' | 'at' 'once' | 'straight' 'away' | 'quickly'
Adv -> 'as' 'soon' 'as' 'possible' | 'as' 'soon' 'as' 'you' 'can' | 'asap' | 'soon' | 'carefully' | 'gently'
Adv -> 'first' 'of' 'all' | 'too' | 'as' 'well'
Done -> 'when' 'you' 'are' 'done' | "when" "you're" 'done' | 'when' 'you' 'have' 'finished' | "when" "you've" 'finished'
Done -> 'when' 'you' 'are' 'finished' | "when" "you're" 'finished' | 'once' 'you' 'are' 'done' | "once" "you're" 'done'
Done -> 'at' 'the' 'end' | 'in' 'the' 'end' | 'afterwards'
Still -> 'now' | 'already' | 'still' | 'currently' | 'right' 'now' | 'at' 'the' 'moment'
Cond[SEM=?s] -> CondW CondS[SEM=?s]
CondW -> 'while' | 'when' | 'whenever' | 'if' | 'as' 'long' 'as'
CondS[SEM=<?p(?x)>] -> NP[SEM=?x, NUM=?n] Cop[NUM=?n] Still? Pred[SEM=?p]
CondS[SEM=<-?p(?x)>] -> NP[SEM=?x, NUM=?n] Cop[NUM=?n] 'not' Pred[SEM=?p]
CondS[SEM=<?p(you)>] -> You Pred[SEM=?p]
CondS[SEM=<doing(?v)>] -> You Still? VP[SEM=?v, FORM=ing]
CondS[SEM=<doing(?v)>] -> VP[SEM=?v, FORM=ing]
During -> 'when' | 'while' | 'as'
After -> 'after' | 'once' | 'as' 'soon' 'as'
Via -> 'through' | 'via' | 'by' 'way' 'of' | 'passing' 'through' | 'going' 'through'
Ben -> 'for' 'me' | 'for' 'us'
Me -> 'me' | 'us'
Neg -> "don't" | 'do' 'not' | 'never' | "don't" 'ever' | 'do' 'not' 'ever' | 'never' 'ever'
Neg -> 'you' ModalNot | "you're" 'not' 'allowed' 'to' | 'you' 'are' 'not' 'allowed' 'to'
Neg -> 'make' 'sure' 'not' 'to' | 'make' 'sure' 'you' "don't" | 'be' 'careful' 'not' 'to' | 'try' 'not' 'to'
Avoid -> 'avoid' | "don't" 'try' | 'never' 'try' | 'stop'
Keep -> 'keep' | 'leave'
Stay -> 'stay' | 'remain'
StayOut -> Stay 'out' 'of' | 'keep' 'out' 'of' | Stay 'away' 'from' | 'keep' 'away' 'from'
You -> 'you' 'are' | "you're"
IWant -> 'i' 'want' | 'i' 'need' | 'i' 'would' 'like' | "i'd" 'like' | 'i' 'would' 'love' | "i'd" 'love'
IWant -> 'can' 'i' 'have' | 'could' 'i' 'have' | 'may' 'i' 'have'
Modal -> 'must' | 'should' | 'has' 'to' | 'have' 'to' | 'needs' 'to' | 'need' 'to' | 'ought' 'to' | 'will' | 'shall'
ModalNot -> Modal 'not' | Modal 'never' | Modal 'not' 'ever' | "mustn't" | "shouldn't" | "can't" | 'cannot' | "won't"
ModalNot -> 'may' 'not' | "mustn't" 'ever' | "shouldn't" 'ever' | 'can' 'never' | 'may' 'never'
Cop[NUM=sg] -> 'is'
Cop[NUM=pl] -> 'are'

# ---- verb phrases (V comes from the lexicon) ----------------------------------------------------
VP[SEM=<?v(?x)>, FORM=?f] -> V[SUB=np, FORM=?f, SEM=?v] NP[SEM=?x]
VP[SEM=<?v(?x,?y)>, FORM=?f] -> V[SUB=np_pp, PREP=?p, FORM=?f, SEM=?v] NP[SEM=?x] P[PREP=?p] NP[SEM=?y]
VP[SEM=<?v(?y)>, FORM=?f] -> V[SUB=pp, PREP=?p, FORM=?f, SEM=?v] P[PREP=?p] NP[SEM=?y]
VP[SEM=<ben(?v(?x))>, FORM=?f] -> V[SUB=np, DAT=yes, FORM=?f, SEM=?v] Me NP[SEM=?x]
VP[SEM=<ben(?v(?x))>, FORM=?f] -> V[SUB=np, DAT=yes, FORM=?f, SEM=?v] NP[SEM=?x] 'to' Me
~ VP[SEM=<ben(?v(?x))>, FORM=?f] -> V[SUB=np, DAT=no, FORM=?f, SEM=?v] Me NP[SEM=?x]
~ VP[SEM=<?v(?x)>, FORM=?f] -> V[SUB=np_prt, PRT=?r, FORM=?f, SEM=?v] NP[SEM=?x] Prt[PRT=?r]
~ VP[SEM=<ben(?v(?x))>, FORM=?f] -> V[SUB=np_prt, PRT=?r, DAT=yes, FORM=?f, SEM=?v] Me NP[SEM=?x] Prt[PRT=?r]
~ VP[SEM=<?v(?x,?y)>, FORM=?f] -> V[SUB=np_pp, PREP=?p, FORM=?f, SEM=?v] NP[SEM=?x] 'back' P[PREP=?p] NP[SEM=?y]
~ VP[SEM=<?v(?x,?y)>, FORM=?f] -> V[SUB=np_pp, PREP=?p, FORM=?f, SEM=?v] NP[SEM=?x] There[PREP=?p, SEM=?y]
~ VP[SEM=<?v(?y)>, FORM=?f] -> V[SUB=pp, PREP=?p, FORM=?f, SEM=?v] There[PREP=?p, SEM=?y]

# "put it inside" (in the thing just named), "put it there", "put it back" (where it was)
There[PREP=in, SEM=<pro_there>] -> 'inside' | 'in' | 'in' 'there' | 'in' 'here'
There[PREP=on, SEM=<pro_there>] -> 'on' 'top' | 'on' 'there'
There[PREP=out_of, SEM=<pro_there>] -> 'out' | 'out' 'of' 'there'
There[PREP=?p, SEM=<pro_there>] -> 'there' | 'over' 'there'
There[PREP=?p, SEM=<pro_back>] -> 'back' | 'back' 'there' | 'back' 'where' 'it' 'was' | 'back' 'where' 'they' 'were'
Prt[PRT=on] -> 'on'
Prt[PRT=off] -> 'off'
Prt[PRT=up] -> 'up'
Prt[PRT=down] -> 'down'
Prt[PRT=out] -> 'out'
Prt[PRT=in] -> 'in'
Prt[PRT=away] -> 'away'
Prt[PRT=over] -> 'over'

# ---- noun phrases ----------------------------------------------------------------------------
NP[SEM=?x, NUM=?n] -> NP1[SEM=?x, NUM=?n]
NP[SEM=<group(?a,?b)>, NUM=pl] -> NP1[SEM=?a] 'and' NP[SEM=?b]
NP[SEM=<group(?a,?b)>, NUM=pl] -> NP1[SEM=?a] ',' NP[SEM=?b]
NP1[SEM=<the(?n)>, NUM=sg] -> Det[DEF=yes, NUM=sg] Nom[SEM=?n, NUM=sg]
NP1[SEM=<every(?n)>, NUM=pl] -> Det[DEF=yes, NUM=pl] Nom[SEM=?n, NUM=pl]
NP1[SEM=<indef(?n)>, NUM=sg] -> Det[DEF=no, NUM=sg] Nom[SEM=?n, NUM=sg]
NP1[SEM=<indef(?n)>, NUM=sg] -> Nom[SEM=?n, NUM=sg]
~ NP1[SEM=<indef(?n)>, NUM=sg] -> Measure 'of'? Nom[SEM=?n, NUM=sg]
~ NP1[SEM=<the(?n)>, NUM=sg] -> Measure 'of' Det[DEF=yes, NUM=sg] Nom[SEM=?n, NUM=sg]
~ NP1[SEM=<anything_but(?x)>, NUM=sg] -> Anything But NP[SEM=?x]
NP1[SEM=<every(?n)>, NUM=pl] -> Nom[SEM=?n, NUM=pl]
NP1[SEM=<every(?n)>, NUM=pl] -> Quant Nom[SEM=?n, NUM=pl]
NP1[SEM=<every(?n)>, NUM=sg] -> Each Nom[SEM=?n, NUM=sg]
NP1[SEM=<pro_it>, NUM=sg] -> 'it' | 'that' | 'this' | 'that' 'one' | 'this' 'one'
NP1[SEM=<pro_them>, NUM=pl] -> 'them' | 'both' | 'both' 'of' 'them' | 'all' 'of' 'them' | 'these' | 'those'
NP1[SEM=<anything>, NUM=sg] -> 'anything' | 'something' | 'any' 'object' | 'any' 'thing'
Quant -> 'all' | 'all' 'the' | 'all' 'of' 'the' | 'both' | 'both' 'the' | 'both' 'of' 'the' | 'any'
Measure -> 'a' 'bit' | 'a' 'little' | 'a' 'portion' | 'a' 'bowl' | 'a' 'bag' | 'a' 'serving' | 'a' 'plate' | 'a' 'glass'
Measure -> 'a' 'batch' | 'some' 'more' | 'a' 'few' | 'a' 'handful'
Anything -> 'anything' | 'something' | 'any' 'object' | 'any' 'thing' | 'everything'
But -> 'except' | 'but' | 'other' 'than' | 'apart' 'from' | 'besides' | 'except' 'for'
Each -> 'every' | 'each' | 'any'
Det[DEF=yes, NUM=sg] -> 'the' | 'this' | 'that' | 'my' | 'your' | 'our'
Det[DEF=yes, NUM=pl] -> 'the' | 'these' | 'those' | 'my' | 'your' | 'our'
Det[DEF=no, NUM=sg] -> 'a' | 'an' | 'some' | 'one'

Nom[SEM=?n, NUM=?m] -> N[SEM=?n, NUM=?m]
Nom[SEM=<\x.(?a(x) & ?n(x))>, NUM=?m] -> Adj[SEM=?a] Nom[SEM=?n, NUM=?m]
Nom[SEM=<\x.(?n(x) & ?p(x))>, NUM=?m] -> Nom[SEM=?n, NUM=?m] PP[SEM=?p]
Nom[SEM=<\x.(?n(x) & ?p(x))>, NUM=?m] -> Nom[SEM=?n, NUM=?m] Rel Pred[SEM=?p]
Rel -> 'that' 'is' | 'which' 'is' | 'that' 'are' | 'which' 'are'
PP[SEM=<?p(?y)>] -> P[SEM=?p] NP[SEM=?y]
Pred[SEM=?a] -> Adj[SEM=?a]
Pred[SEM=<?p(?y)>] -> P[PRED=yes, SEM=?p] NP[SEM=?y]

# ---- prepositions: the classes that verb forms and relations of a lexicon name ------------------
P[PREP=in, PRED=yes, SEM=<\y x.loc_in(x,y)>] -> 'in' | 'into' | 'inside' | 'inside' 'of'
P[PREP=on, PRED=yes, SEM=<\y x.loc_on(x,y)>] -> 'on' | 'onto' | 'on' 'top' 'of' | 'upon'
P[PREP=at, PRED=yes, SEM=<\y x.loc_at(x,y)>] -> 'at' | 'by' | 'near' | 'next' 'to' | 'beside' | 'in' 'front' 'of'
P[PREP=to, PRED=no, SEM=<\y x.loc_to(x,y)>] -> 'to' | 'towards' | 'toward'
P[PREP=from, PRED=no, SEM=<\y x.loc_from(x,y)>] -> 'from' | 'off' | 'off' 'of'
P[PREP=out_of, PRED=no, SEM=<\y x.loc_out_of(x,y)>] -> 'out' 'of'
P[PREP=of, PRED=no, SEM=<\y x.loc_of(x,y)>] -> 'of'
P[PREP=through, PRED=no, SEM=<\y x.loc_through(x,y)>] -> 'through' | 'via' | 'across'
"""

#: Categories whose nodes are clauses: each output item is tagged with the span of one.
CLAUSES = ("CL", "CLT", "CLA", "CLB")

#: How a diagnostic names what the grammar expected next.
_EXPECT_NAMES = {
    "NP": "a thing", "NP1": "a thing", "Nom": "a thing", "N": "a thing", "Det": "a thing",
    "P": "a preposition", "PP": "a preposition", "Pred": "a state or a place",
    "V": "a verb", "VP": "a verb", "Task": "a verb", "TaskIng": "a verb in -ing",
    "Conj": "'and'", "ConjW": "'and'", "Adj": "an adjective", "Modal": "'should'", "ModalNot": "'must not'",
    "Cop": "'is'", "Ben": "'for me'", "Me": "'me'", "Rel": "'that is'", "CLT": "'without'",
    "Cond": "'while'", "CondS": "a state", "CondW": "'while'", "There": "'there'", "Prt": "a particle",
    "Adv": "'now'", "Done": "'when you are done'", "Still": "'already'", "CLA": "'after'", "CLB": "'before'",
    "Via": "'through'", "Measure": "a thing", "Anything": "'anything'", "But": "'except'",
}


NULL = "_null_"  # the empty word: only in the grammar made for the recogniser (optional parts)


def _optional_name(sym: str) -> str:
    return "OPT_" + re.sub(r"[^A-Za-z0-9]+", "_", sym).strip("_")


def _expand_optional(line: str, expand: bool = True, optionals: dict[str, str] | None = None) -> list[str]:
    """Expand ``A -> B? C`` into ``A -> C`` and ``A -> B C`` (or, with ``expand=False``, into
    ``A -> OPT_B C`` with ``OPT_B -> B | _null_`` recorded in ``optionals``)."""
    lhs, _, rhs = line.partition("->")
    alternatives = [a.split() for a in rhs.split(" | ")]
    out = []
    for alt in alternatives:
        variants: list[list[str]] = [[]]
        for sym in alt:
            optional = sym.endswith("?") and ("[" not in sym or sym.endswith("]?"))
            if optional and not expand:
                sym = sym[:-1]
                name = _optional_name(sym)
                if optionals is not None:
                    optionals[name] = f"{name} -> {sym} | '{NULL}'"
                variants = [v + [name] for v in variants]
            elif optional:
                sym = sym[:-1]
                variants = [*variants, *(v + [sym] for v in variants)]
            else:
                variants = [v + [sym] for v in variants]
        out += [f"{lhs.strip()} -> {' '.join(v)}" for v in variants if v]
    return out


def core_rules(expand: bool = True, spoken: bool = False) -> list[str]:
    """The core grammar as NLTK rules; ``expand=False`` keeps optional parts as ``OPT_`` rules
    that derive the empty word ``_null_`` (compact, for the recogniser's JSGF grammar);
    ``spoken``: the rules for spoken commands (without the typed-only "~ " ones)."""
    rules = []
    optionals: dict[str, str] = {}
    for raw in CORE_GRAMMAR.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith(("~ ", "= ")):
            if (line[0] == "~") == spoken:
                continue
            line = line[2:]
        if line.startswith("%"):
            rules.append(line)
            continue
        rules += _expand_optional(line, expand, optionals)
    return rules + list(optionals.values())


def _quote(phrase: str) -> str:
    return " ".join(f'"{w}"' if "'" in w else f"'{w}'" for w in phrase.split())


def _pred(prefix: str, word: str) -> str:
    return f"{prefix}_{re.sub(r'[^a-z0-9]+', '_', word).strip('_')}"


def lexical_rules(world: World, spoken: bool = False) -> list[str]:
    """The lexical productions of a domain: nouns and adjectives of its things, its verbs and states.

    ``spoken``: for the recogniser, without the attribute adjectives (states that only narrow a
    description, "blue", "big"): short words the recogniser heard for "the" in every other command."""
    lex = world.lexicon
    rules: set[str] = set()
    things = [e.thing for e in world.entities.values() if e.const != "robot"]
    things += [t for c, t in lex.things.items() if c not in world.entities]  # known words, absent things
    for thing in things:
        for noun in thing.nouns:
            rules.add(f"N[NUM=sg, SEM=<\\x.{_pred('n', noun)}(x)>] -> {_quote(noun)}")
        for noun, pl in zip(thing.nouns, thing.plurals, strict=False):
            rules.add(f"N[NUM=pl, SEM=<\\x.{_pred('n', noun)}(x)>] -> {_quote(pl)}")
        for adj in thing.adjectives:
            rules.add(f"Adj[KIND=prop, SEM=<\\x.{_pred('j', adj)}(x)>] -> {_quote(adj)}")
    for state in lex.states.values():
        if spoken and not any(s.fluent for s in state.senses):
            continue
        for word in state.words:
            rules.add(f"Adj[KIND=state, SEM=<\\x.s_{state.key}(x)>] -> {_quote(word)}")
    for verb in lex.verbs.values():
        dat = "yes" if verb.for_me else "no"
        inflected = [("base", w) for w in verb.words]
        inflected += [("ing", g) for g in (verb.gerunds or [gerund(w) for w in verb.words])]
        for form in verb.forms:
            parts = form.split()
            if len(parts) == 1:
                feats, sem = "SUB=np", f"\\x.a_{verb.key}(x)"
            elif len(parts) == 3:
                feats, sem = f"SUB=np_pp, PREP={parts[1]}", f"\\x y.a_{verb.key}(x,y)"
            else:
                feats, sem = f"SUB=pp, PREP={parts[0]}", f"\\x.a_{verb.key}(x)"
            for f, word in inflected:
                rules.add(f"V[{feats}, DAT={dat}, FORM={f}, SEM=<{sem}>] -> {_quote(word)}")
                head, _, particle = word.rpartition(" ")
                if len(parts) == 1 and head and particle in PARTICLES:  # "switch the oven on"
                    rules.add(f"V[SUB=np_prt, PRT={particle}, DAT={dat}, FORM={f}, SEM=<{sem}>] -> {_quote(head)}")
    return sorted(rules)


#: Particles a phrasal verb of the lexicon may leave after its object ("turn the oven on"); each
#: has a ``Prt`` production in the core grammar.
PARTICLES = ("on", "off", "up", "down", "out", "in", "away", "over")


@dataclass
class Token:
    text: str
    start: int
    end: int


# words (letters of any alphabet, digits, an inner apostrophe), clause punctuation, and any other
# symbol that is no punctuation (an emoji, a currency sign): a word the vocabulary lacks, named whole
_TOKEN = re.compile(r"[^\W_]+(?:'[^\W_]+)?|'[^\W_]+|[,;.!?]|[^\w\s]")


def tokenize(sentence: str) -> list[Token]:
    """Lower-case word tokens with character offsets; final ``.!?`` dropped, inner ones are ``.``.

    A word of letters outside the lexicon's alphabet ("cüp") is one token, so that it is named
    whole; punctuation other than ``,;.!?`` (hyphens, quotes, dashes, brackets) separates words;
    a symbol (an emoji) is a token of its own. Words are compared in Unicode's compatibility form
    (full-width letters are letters)."""
    text = sentence.replace("\u2019", "'").replace("\u2018", "'")
    tokens = []
    for m in _TOKEN.finditer(text):
        word = m.group()
        if len(word) == 1 and not word.isalnum() and word not in ",;.!?'" and unicodedata.category(word)[0] == "P":
            continue  # punctuation that separates words
        if word == "'":
            continue
        tokens.append(Token(unicodedata.normalize("NFKC", word).lower(), m.start(), m.end()))
    while tokens and tokens[-1].text in ".!?":
        tokens.pop()
    for t in tokens:
        if t.text in "!?":
            t.text = "."
    return tokens


@dataclass
class Parse:
    """One reading: its logical form and the token spans of its clauses, in order."""

    sem: object  # nltk.sem.logic.Expression, beta-reduced
    clauses: list[tuple[int, int]]  # token index ranges [start, end)


_LINK = "~"  # marks the nonterminals that stand for "any variant of a category" in the CFG


class CompiledGrammar:
    """A feature grammar compiled into a plain CFG, with the meaning of each ground production.

    NLTK parses feature grammars by unifying feature structures on every chart edge, which
    deep-copies the SEM terms each time (0.1-0.5 s a sentence here). The features other than
    SEM all have finite domains, so each production is grounded over the values of its
    variables (``VP[FORM=?f] -> V[FORM=?f] NP``: one production for ``base``, one for ``ing``);
    a category used with fewer features (``NP`` for both ``NP[NUM=sg]`` and ``NP[NUM=pl]``)
    becomes a link nonterminal with a unary production to each variant. The CFG parses in a few
    milliseconds; the meaning of a tree is then composed bottom-up with the SEM features of the
    original productions (by nltk.sem application and beta reduction), so the semantics are
    exactly those written in the feature grammar. The JSGF grammar of the recogniser
    (:mod:`kejia_bt.nlu.speech`) is made from the same CFG.
    """

    def __init__(self, grammar: FeatureGrammar) -> None:
        self.source = grammar
        domains: dict[str, set[str]] = {}
        for prod in grammar.productions():
            for sym in [prod.lhs(), *prod.rhs()]:
                if isinstance(sym, str):
                    continue
                for feat, val in sym.items():
                    if feat != TYPE and feat != "SEM" and not isinstance(val, FVariable):
                        domains.setdefault(str(feat), set()).add(str(val))
        ground: list[tuple[str, tuple, Production, dict]] = []
        lhs_symbols: dict[str, set[str]] = {}
        for prod in grammar.productions():
            syms = [prod.lhs(), *(s for s in prod.rhs() if not isinstance(s, str))]
            variables: dict[FVariable, set[str]] = {}
            for sym in syms:
                for feat, val in sym.items():
                    if feat not in (TYPE, "SEM") and isinstance(val, FVariable):
                        dom = domains.get(str(feat), set())
                        variables[val] = variables[val] & dom if val in variables else set(dom)
            names = list(variables)
            for values in itertools.product(*(sorted(variables[v]) for v in names)):
                assign = dict(zip(names, values, strict=True))
                lhs = _ground_name(prod.lhs(), assign)
                rhs = tuple(s if isinstance(s, str) else Nonterminal(_ground_name(s, assign)) for s in prod.rhs())
                ground.append((lhs, rhs, prod, assign))
                lhs_symbols.setdefault(_name_cat(lhs), set()).add(lhs)
        productions: list[Production] = []
        self.meanings: dict[tuple[str, tuple[str, ...]], list[Production]] = {}
        links: dict[str, list[str]] = {}
        for lhs, rhs, prod, _ in ground:
            new_rhs = []
            for nt in rhs:
                if isinstance(nt, str):  # a terminal
                    new_rhs.append(nt)
                    continue
                sym = str(nt)
                options = [o for o in sorted(lhs_symbols.get(_name_cat(sym), ())) if _compatible(sym, o)]
                if options == [sym]:
                    new_rhs.append(Nonterminal(sym))
                else:
                    link = sym + _LINK
                    links.setdefault(link, options)
                    new_rhs.append(Nonterminal(link))
            key = (lhs, tuple(s if isinstance(s, str) else str(s) for s in new_rhs))
            if key not in self.meanings:
                productions.append(Production(Nonterminal(lhs), new_rhs))
            self.meanings.setdefault(key, []).append(prod)
        for link, options in links.items():
            productions += [Production(Nonterminal(link), [Nonterminal(o)]) for o in options]
        start = "START" + _LINK
        starts = sorted(lhs_symbols.get(str(grammar.start()[TYPE]), ()))
        productions += [Production(Nonterminal(start), [Nonterminal(s)]) for s in starts]
        self.cfg = CFG(Nonterminal(start), productions)
        self.terminals = frozenset(t for p in productions for t in p.rhs() if isinstance(t, str))

    def meanings_of(self, tree) -> list[object]:
        """The meanings (SEM terms, not yet reduced) of a CFG tree, one per reading."""
        label = str(tree.label())
        if label.endswith(_LINK):
            return self.meanings_of(tree[0])
        key = (label, tuple(str(c.label()) if not isinstance(c, str) else c for c in tree))
        children = [self.meanings_of(c) if not isinstance(c, str) else [None] for c in tree]
        out: list[object] = []
        for prod in self.meanings.get(key, []):
            sem = prod.lhs().get("SEM")
            rhs = prod.rhs()
            for combo in itertools.product(*children):
                if sem is None:
                    out.append(None)
                    continue
                bindings = {}
                for sym, value in zip(rhs, combo, strict=True):
                    if not isinstance(sym, str) and isinstance(sym.get("SEM"), FVariable) and value is not None:
                        bindings[sym["SEM"]] = value
                out.append(sem.substitute_bindings(bindings) if bindings else sem)
        return out


def _ground_name(sym, assign: dict) -> str:
    feats = []
    for feat, val in sorted(sym.items(), key=lambda kv: str(kv[0])):
        if feat == TYPE or feat == "SEM":
            continue
        val = assign.get(val, val) if isinstance(val, FVariable) else val
        feats.append(f"{feat}={val}")
    cat = str(sym[TYPE])
    return f"{cat}[{','.join(feats)}]" if feats else cat


def _name_cat(name: str) -> str:
    return name.partition("[")[0].rstrip(_LINK)


def _name_feats(name: str) -> dict[str, str]:
    inside = name.rstrip(_LINK).partition("[")[2].rstrip("]")
    return dict(f.split("=", 1) for f in inside.split(",")) if inside else {}


def _compatible(want: str, have: str) -> bool:
    a, b = _name_feats(want), _name_feats(have)
    return all(b.get(k, v) == v for k, v in a.items())


@dataclass
class Language:
    """The grammar of one world (domain + instance + lexicon) and a parser for it."""

    world: World
    rules: list[str]
    compiled: CompiledGrammar

    @classmethod
    def of(cls, world: World) -> Language:
        rules = core_rules() + lexical_rules(world)
        return cls(world, rules, CompiledGrammar(FeatureGrammar.fromstring("\n".join(rules))))

    @property
    def vocabulary(self) -> frozenset[str]:
        return self.compiled.terminals

    def parse(self, tokens: list[Token]) -> tuple[list[Parse], int, set[str]]:
        """All readings; when there are none, how many tokens fit and what was expected next.

        Raises:
            TooComplex: more than :data:`MAX_TREES` parse trees (a long chain of attachments
                that can each go two ways), or the chart parser's own time limit was hit.
        """
        words = [t.text for t in tokens]
        parser = _bounded(BottomUpLeftCornerChartParser, self.compiled.cfg)
        try:
            chart = parser.chart_parse(words)
        except TimeoutError:
            raise TooComplex(f"reading it took more than {PARSE_SECONDS:g} s") from None
        count = _count_trees(chart, self.compiled.cfg.start())
        if count > MAX_TREES:
            raise TooComplex(f"it can be read in more than {MAX_TREES} ways")
        parses = []
        seen = set()
        try:
            trees = list(chart.parses(self.compiled.cfg.start()))
        except ValueError:  # NLTK's own bound on parse-tree nodes
            raise TooComplex(f"it can be read in more than {MAX_TREES} ways") from None
        for tree in trees:
            spans = _clause_spans(tree)
            for sem in self.compiled.meanings_of(tree):
                reduced = sem.simplify()  # type: ignore[attr-defined]
                key = (str(reduced), tuple(spans))
                if key not in seen:
                    seen.add(key)
                    parses.append(Parse(reduced, spans))
        if parses:
            return parses, len(words), set()
        return [], *self.diagnose(words)

    def diagnose(self, words: list[str]) -> tuple[int, set[str]]:
        """How many leading words some sentence of the grammar starts with, and what may follow."""
        try:
            chart = _bounded(EarleyChartParser, self.compiled.cfg).chart_parse(words)
        except TimeoutError:
            raise TooComplex(f"reading it took more than {PARSE_SECONDS:g} s") from None
        furthest = 0
        for edge in chart.edges():
            if not isinstance(edge, LeafEdge) and edge.length() > 0:
                furthest = max(furthest, edge.end())
        expected: set[str] = set()
        for edge in chart.edges():
            if isinstance(edge, LeafEdge) or edge.end() != furthest or edge.is_complete():
                continue
            nxt = edge.nextsym()
            if isinstance(nxt, str):
                expected.add(f"'{nxt}'")
            else:
                expected.add(_EXPECT_NAMES.get(_name_cat(str(nxt)), ""))
        expected.discard("")
        return furthest, expected


#: Bounds on one sentence: the readings enumerated, and the seconds the chart parsers may take.
MAX_TREES = 256
PARSE_SECONDS = 5.0


class TooComplex(Exception):
    """A sentence with too many readings to enumerate (the caller says so in one line)."""


def _bounded(parser_class, cfg):
    """A chart parser with NLTK's own time limit where this NLTK has one (3.10 and later)."""
    try:
        return parser_class(cfg, trace=0, max_time=PARSE_SECONDS)
    except TypeError:
        return parser_class(cfg, trace=0)


def _count_trees(chart, start) -> int:
    """The number of parse trees of the chart (without building them; cyclic ones not counted)."""
    memo: dict = {}

    def count(edge) -> int:
        if edge in memo:
            return memo[edge]
        if isinstance(edge, LeafEdge):
            return 1
        if edge.is_incomplete():
            return 0
        memo[edge] = 0  # a cycle back to this edge adds nothing
        total = 0
        for cpl in chart.child_pointer_lists(edge):
            n = 1
            for child in cpl:
                n *= count(child)
                if n == 0:
                    break
            total += n
            if total > MAX_TREES:
                break
        memo[edge] = total
        return total

    return sum(count(e) for e in chart.select(start=0, end=chart.num_leaves(), lhs=start))


def _cat(symbol) -> str:
    return _name_cat(str(symbol))


def _clause_spans(tree) -> list[tuple[int, int]]:
    spans: list[tuple[int, int]] = []

    def walk(node, start: int) -> int:
        if isinstance(node, str):
            return start + 1
        pos = start
        for child in node:
            pos = walk(child, pos)
        if _cat(node.label()) in CLAUSES:
            spans.append((start, pos))
        return pos

    walk(tree, 0)
    spans.sort()
    return spans


def preposition_words() -> dict[str, list[str]]:
    """The words of each preposition class of the core grammar (for the lexicon's documentation)."""
    out: dict[str, list[str]] = {k: [] for k in PREPOSITIONS}
    for rule in core_rules():
        m = re.match(r"P\[PREP=(\w+),", rule)
        if m:
            out[m.group(1)].append(" ".join(re.findall(r"'([^']+)'", rule.partition("->")[2])))
    return out
