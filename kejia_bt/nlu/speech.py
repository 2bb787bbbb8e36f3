"""Speech recognition (SPR): offline, with pocketsphinx, constrained by the command grammar.

``recognise("cmd.wav", "domains/kitchen.lp")`` returns the words heard, which
:func:`kejia_bt.nlu.parse_command` then understands (:func:`understand` does both). The
recogniser uses no statistical language model: it searches only the sentences of a JSGF grammar
made from the same grammar and lexicon the parser uses (:func:`jsgf`). The acoustic model and the pronouncing
dictionary are the en-us ones in the pocketsphinx wheel; words the dictionary lacks are left out
of the JSGF grammar (they can be typed, not said), and :func:`jsgf_report` lists them.

How the JSGF grammar reaches the decoder: pocketsphinx's own JSGF compiler copies a rule's
states at every reference to it and allows no recursion but a rule calling itself at its end;
the command grammar is recursive (a noun phrase in a prepositional phrase in a noun phrase) and
would become a finite-state grammar of tens of thousands of words that takes many seconds per
utterance. :func:`compile_jsgf` compiles the JSGF text itself: each group of mutually recursive
rules by the regular approximation of Mohri and Nederhof (2001) (exact unless the rules are
self-embedding, and a superset then), each rule's automaton determinised and minimised before it
is used, so the public rule becomes a minimal automaton of a few hundred states, which is given
to the decoder as its finite-state grammar.

Two passes: that regular approximation has lost the types only the parser checks, so the
first pass may hear words that mean nothing ("press the mug" for "press the button"). Then the
same samples are searched again in a grammar of plain commands typed by their verbs' arguments,
made from the lexicon alone (:func:`typed_jsgf`), and what that hears is taken if it means
something and the same samples 4 % slower are heard to mean the same (:data:`VOTES`). What the
first pass heard is checked on the samples 4 % faster (:data:`CHECKS`): if they mean something
else, the second pass decides, and nothing is taken without it (:class:`Recognition`;
bench/results/speech.md). The decoders are made once per process and language.
"""

from __future__ import annotations

import functools
import itertools
import os
import re
import wave
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kejia_bt.errors import KejiaError
from kejia_bt.graphs import strongly_connected
from kejia_bt.nlu.grammar import NULL, CompiledGrammar, Language, core_rules, lexical_rules
from kejia_bt.nlu.lexicon import PREPOSITIONS

SAMPLE_RATE = 16000
_PUNCTUATION = {",", ";", "."}


class SpeechError(KejiaError):
    """A recording that cannot be read, or speech that matched no sentence of the grammar."""


@functools.lru_cache(maxsize=1)
def _dictionary() -> frozenset[str]:
    words = set()
    with open(_model_dir() / "en-us" / "cmudict-en-us.dict", encoding="utf-8") as f:
        for line in f:
            word = line.split(" ", 1)[0]
            words.add(re.sub(r"\(\d+\)$", "", word))
    return frozenset(words)


def _model_dir() -> Path:
    import pocketsphinx

    return Path(pocketsphinx.__file__).parent / "model"


def _speech_grammar(lang: Language) -> CompiledGrammar:
    """The command grammar with its optional parts kept as rules (the parser's has them expanded)."""
    from nltk.grammar import FeatureGrammar

    return CompiledGrammar(FeatureGrammar.fromstring("\n".join(core_rules(expand=False, spoken=True)
                                                                + lexical_rules(lang.world, spoken=True))))


def jsgf_rules(lang: Language) -> tuple[dict[str, list[list[str]]], str, set[str]]:
    """The recogniser's grammar as rules ``name -> alternatives`` (lists of words and ``<rule>``s).

    Returns ``(rules, public rule name, words left out for want of a pronunciation)``.
    """
    cfg = _speech_grammar(lang).cfg
    dictionary = _dictionary() | {NULL}
    missing: set[str] = set()
    prods: dict[str, list[tuple[tuple[bool, str], ...]]] = {}
    for p in cfg.productions():
        rhs: list[tuple[bool, str]] = []
        dropped = False
        if any(isinstance(sym, str) and sym in _PUNCTUATION for sym in p.rhs()):
            continue  # commas are not heard: a spoken command says "and", "then" (optional ones stay optional)
        for sym in p.rhs():
            if isinstance(sym, str):
                if sym in _PUNCTUATION:
                    continue
                if sym not in dictionary:
                    missing.add(sym)
                    dropped = True
                    break
                rhs.append((False, sym))
            else:
                rhs.append((True, str(sym)))
        if not dropped:
            prods.setdefault(str(p.lhs()), []).append(tuple(rhs))
    # keep what can still derive words (a rule all of whose words lack pronunciations is gone)
    productive: set[str] = set()
    changed = True
    while changed:
        changed = False
        for lhs, options in prods.items():
            if lhs not in productive and any(all(not r or t in productive for r, t in alt) for alt in options):
                productive.add(lhs)
                changed = True
    start = str(cfg.start())
    if start not in productive:
        raise SpeechError(f"{lang.world.domain}: no sentence of the command language can be said (no pronunciations)")
    names: dict[str, str] = {}
    todo = [start]
    rules: dict[str, list[list[str]]] = {}
    while todo:  # the rules reachable from the start, numbered in the order they are met
        nt = todo.pop(0)
        name = names.setdefault(nt, f"r{len(names)}")
        written: list[tuple[str, ...]] = []
        for alt in prods[nt]:
            if not all(not r or t in productive for r, t in alt):
                continue
            out: list[str] = []
            for is_rule, sym in alt:
                if not is_rule:
                    out.append(sym)
                    continue
                if sym not in names:
                    names[sym] = f"r{len(names)}"
                    todo.append(sym)
                out.append(f"<{names[sym]}>")
            written.append(tuple(out or [NULL]))
        rules[name] = [list(a) for a in dict.fromkeys(written)]
    return rules, names[start], missing


def _factor(alts: list[list[str]]) -> list[str]:
    """Alternatives with common prefixes merged: ``a b | a c | a`` -> ``a [( b | c )]``.

    pocketsphinx copies a rule for every reference to it, so ``<cl> | <cl> <clt>`` would hold
    two copies of a clause where ``<cl> [<clt>]`` holds one.
    """
    trie: dict = {}
    for alt in alts:
        node = trie
        for sym in alt:
            node = node.setdefault(sym, {})
        node[""] = {}

    def emit(node: dict) -> list[str]:
        out = []
        for sym, child in node.items():
            if sym == "":
                out.append("")
                continue
            rest = emit(child)
            body = [r for r in rest if r]
            if not body:
                out.append(sym)
                continue
            group = body[0] if len(body) == 1 and " | " not in body[0] else f"( {' | '.join(body)} )"
            out.append(f"{sym} [ {group} ]" if "" in rest else f"{sym} {group}")
        return out

    return emit(trie)


def jsgf(lang: Language) -> str:
    """The JSGF grammar of a command language (the recogniser's constraint)."""
    rules, public, _ = jsgf_rules(lang)
    lines = ["#JSGF V1.0;", "grammar kejia;", f"public <command> = <{public}>;"]
    for n, alts in rules.items():
        alts = [[("<NULL>" if s == NULL else s) for s in a] for a in alts]
        lines.append(f"<{n}> = " + " | ".join(_factor(alts)) + ";")
    return "\n".join(lines) + "\n"


def jsgf_report(lang: Language) -> list[str]:
    """The words of the command language that the recogniser cannot hear (no pronunciation)."""
    return sorted(jsgf_rules(lang)[2] - {NULL})


def read_wav(path: str | Path) -> np.ndarray:
    """16-bit PCM samples of a WAV file at 16 kHz mono (other rates and stereo are converted)."""
    path = Path(path)
    try:
        with wave.open(str(path), "rb") as w:
            rate, channels, width = w.getframerate(), w.getnchannels(), w.getsampwidth()
            frames = w.readframes(w.getnframes())
    except (OSError, wave.Error, EOFError) as exc:
        raise SpeechError(f"{path}: not a readable WAV file ({exc})") from None
    if width != 2:
        raise SpeechError(f"{path}: {8 * width}-bit samples; the recogniser reads 16-bit PCM")
    samples = np.frombuffer(frames, dtype="<i2").astype(np.float64)
    if channels > 1:
        samples = samples.reshape(-1, channels).mean(axis=1)
    if rate != SAMPLE_RATE:
        samples = resample(samples, rate, SAMPLE_RATE)
    return np.clip(np.round(samples), -32768, 32767).astype("<i2")


def _dithered(samples: np.ndarray) -> np.ndarray:
    """The samples with a little noise (fixed seed: the same file gives the same words).

    Synthetic or gated recordings hold stretches of exact digital silence; the recogniser's
    noise and energy estimates go wrong on them (espeak-ng speech is misheard without this).
    """
    pad = np.zeros(SAMPLE_RATE // 4)  # and a quarter second of silence before and after
    padded = np.concatenate([pad, samples.astype(np.float64), pad])
    noise = np.random.default_rng(0).normal(0.0, 20.0, len(padded))
    return np.clip(np.round(padded + noise), -32768, 32767).astype("<i2")


def resample(samples: np.ndarray, rate: int, to: int) -> np.ndarray:
    """Band-limited resampling by the Fourier method (as scipy.signal.resample does)."""
    n = len(samples)
    m = int(round(n * to / rate))
    if n == 0 or m == 0:
        return np.zeros(0)
    spectrum = np.fft.rfft(samples)
    keep = min(len(spectrum), m // 2 + 1)
    out = np.zeros(m // 2 + 1, dtype=complex)
    out[:keep] = spectrum[:keep]
    return np.fft.irfft(out, m) * (m / n)


# --- from JSGF to a minimal finite-state grammar ------------------------------------------------
#
# pocketsphinx compiles JSGF by copying a rule's states at every reference to it, so the command
# grammar would become a finite-state grammar of ~30 000 words that takes seconds to load and
# tens of seconds per utterance to search. The same language as a minimal deterministic
# automaton has a few hundred states: each rule of the JSGF text is compiled here (children
# first), determinised and minimised, and the automaton of the public rule is given to the
# decoder as its FSG. The recogniser is constrained by exactly the language of the JSGF text.


@dataclass
class Automaton:
    """A finite automaton over words: ``arcs[state]`` maps a word (None: no word) to next states."""

    start: int
    finals: set[int]
    arcs: list[dict[str | None, set[int]]]

    @property
    def size(self) -> int:
        return len(self.arcs)

    @property
    def n_arcs(self) -> int:
        return sum(len(ds) for out in self.arcs for ds in out.values())

    def accepts(self, words: list[str]) -> bool:
        current = self._closure({self.start})
        for w in words:
            current = self._closure({d for q in current for d in self.arcs[q].get(w, ())})
        return bool(current & self.finals)

    def _closure(self, states: set[int]) -> set[int]:
        todo, seen = list(states), set(states)
        while todo:
            q = todo.pop()
            for d in self.arcs[q].get(None, ()):
                if d not in seen:
                    seen.add(d)
                    todo.append(d)
        return seen

    def determinise(self) -> Automaton:
        """Subset construction from the start (unreachable states are gone)."""
        closures: dict[int, frozenset[int]] = {}

        def closure(states) -> frozenset[int]:
            out: set[int] = set()
            for q in states:
                c = closures.get(q)
                if c is None:
                    c = closures[q] = frozenset(self._closure({q}))
                out |= c
            return frozenset(out)

        first = closure([self.start])
        index = {first: 0}
        arcs: list[dict[str | None, set[int]]] = [dict()]
        finals = set()
        todo = [first]
        while todo:
            subset = todo.pop()
            q = index[subset]
            if subset & self.finals:
                finals.add(q)
            moves: dict[str, set[int]] = {}
            for s in subset:
                for w, ds in self.arcs[s].items():
                    if w is not None:
                        moves.setdefault(w, set()).update(ds)
            for w, ds in moves.items():
                target = closure(ds)
                t = index.get(target)
                if t is None:
                    t = index[target] = len(arcs)
                    arcs.append(dict())
                    todo.append(target)
                arcs[q][w] = {t}
        return Automaton(0, finals, arcs)

    def epsilon_free(self) -> Automaton:
        """The same language without null arcs, reachable and live states only (not deterministic)."""
        closures = [self._closure({q}) for q in range(self.size)]
        arcs: list[dict[str | None, set[int]]] = []
        for q in range(self.size):
            out: dict[str | None, set[int]] = {}
            for p in closures[q]:
                for w, ds in self.arcs[p].items():
                    if w is not None:
                        out.setdefault(w, set()).update(ds)
            arcs.append(out)
        finals = {q for q in range(self.size) if closures[q] & self.finals}
        return Automaton(self.start, finals, arcs)._trimmed()

    def _trimmed(self) -> Automaton:
        reach, todo = {self.start}, [self.start]
        while todo:
            for ds in self.arcs[todo.pop()].values():
                for d in ds:
                    if d not in reach:
                        reach.add(d)
                        todo.append(d)
        back: dict[int, set[int]] = {}
        for q in reach:
            for ds in self.arcs[q].values():
                for d in ds:
                    back.setdefault(d, set()).add(q)
        live, todo = set(self.finals & reach), list(self.finals & reach)
        while todo:
            for p in back.get(todo.pop(), ()):
                if p not in live:
                    live.add(p)
                    todo.append(p)
        order = {q: i for i, q in enumerate([self.start, *sorted(live - {self.start})])}
        arcs: list[dict[str | None, set[int]]] = [dict() for _ in order]
        for q, i in order.items():
            for w, ds in self.arcs[q].items():
                kept = {order[d] for d in ds if d in order}
                if kept:
                    arcs[i][w] = kept
        return Automaton(0, {order[f] for f in self.finals if f in order}, arcs)

    def compact(self, budget: int = 20000) -> Automaton:
        """The minimal automaton, or (above ``budget`` arcs, where determinising takes long in
        Python) the automaton without null arcs."""
        return self.minimise() if self.n_arcs <= budget else self.epsilon_free()

    def minimise(self) -> Automaton:
        """The minimal deterministic automaton: determinise, drop dead states, merge equivalent
        states (Moore's partition refinement)."""
        d = self.determinise()
        back: list[set[int]] = [set() for _ in d.arcs]
        for q, out in enumerate(d.arcs):
            for ds in out.values():
                for t in ds:
                    back[t].add(q)
        live, todo = set(d.finals), list(d.finals)
        while todo:
            for p in back[todo.pop()]:
                if p not in live:
                    live.add(p)
                    todo.append(p)
        if d.start not in live:
            return Automaton(0, set(), [dict()])
        states = sorted(live)
        delta = {q: {w: next(iter(ds)) for w, ds in d.arcs[q].items() if w is not None and next(iter(ds)) in live}
                 for q in states}
        cls = _refine(states, delta, d.finals)
        order: dict[int, int] = {}
        for q in [d.start, *states]:  # the start becomes state 0
            order.setdefault(cls[q], len(order))
        arcs: list[dict[str | None, set[int]]] = [dict() for _ in order]
        finals = set()
        for q in states:
            c = order[cls[q]]
            if q in d.finals:
                finals.add(c)
            for w, t in delta[q].items():
                arcs[c][w] = {order[cls[t]]}
        return Automaton(0, finals, arcs)


def _refine(states: list[int], delta: dict[int, dict[str, int]], finals: set[int]) -> dict[int, int]:
    """Hopcroft's partition refinement: the class of each state of a trimmed DFA."""
    inverse: dict[tuple[str, int], set[int]] = {}
    for q in states:
        for w, t in delta[q].items():
            inverse.setdefault((w, t), set()).add(q)
    words = sorted({w for q in states for w in delta[q]})
    blocks: list[set[int]] = [b for b in (set(finals) & set(states), set(states) - finals) if b]
    block_of = {q: i for i, b in enumerate(blocks) for q in b}
    work = {(i, w) for i in range(len(blocks)) for w in words}
    while work:
        i, w = work.pop()
        pre: set[int] = set()
        for t in blocks[i]:
            pre |= inverse.get((w, t), set())
        touched: dict[int, set[int]] = {}
        for q in pre:
            touched.setdefault(block_of[q], set()).add(q)
        for j, inside in touched.items():
            if len(inside) == len(blocks[j]):
                continue
            outside = blocks[j] - inside
            small, large = (inside, outside) if len(inside) <= len(outside) else (outside, inside)
            blocks[j] = large
            k = len(blocks)
            blocks.append(small)
            for q in small:
                block_of[q] = k
            for v in words:
                if (j, v) in work:
                    work.add((k, v))
                else:
                    work.add((k, v) if len(small) <= len(large) else (j, v))
    return block_of


class _Builder:
    """An NFA under construction, into which finished automata are copied."""

    def __init__(self) -> None:
        self.arcs: list[dict[str | None, set[int]]] = []

    def state(self) -> int:
        self.arcs.append(dict())
        return len(self.arcs) - 1

    def arc(self, a: int, word: str | None, b: int) -> None:
        self.arcs[a].setdefault(word, set()).add(b)

    def copy(self, auto: Automaton, a: int, b: int) -> None:
        base = len(self.arcs)
        self.arcs += [dict() for _ in range(auto.size)]
        for q, out in enumerate(auto.arcs):
            for w, ds in out.items():
                for d in ds:
                    self.arc(base + q, w, base + d)
        self.arc(a, None, base + auto.start)
        for f in auto.finals:
            self.arc(base + f, None, b)

    def path(self, a: int, symbols: list[tuple[bool, str]], b: int, automata: dict[str, Automaton]) -> None:
        """Words and (finished) rules from ``a`` to ``b``."""
        current = a
        for i, (is_rule, sym) in enumerate(symbols):
            nxt = b if i == len(symbols) - 1 else self.state()
            if is_rule:
                self.copy(automata[sym], current, nxt)
            else:
                self.arc(current, sym, nxt)
            current = nxt
        if not symbols:
            self.arc(a, None, b)


_JSGF_TOKEN = re.compile(r"<[^>]+>|[()\[\]|]|[^\s()\[\]|<>]+")


def _jsgf_to_cfg(text: str) -> tuple[dict[str, list[list[tuple[bool, str]]]], str]:
    """The rules of a JSGF text as plain alternatives; each ``( )`` or ``[ ]`` group becomes a rule."""
    bodies: dict[str, str] = {}
    public = ""
    for line in text.splitlines():
        m = re.match(r"^(public\s+)?<([^>]+)>\s*=\s*(.*);\s*$", line.strip())
        if m:
            bodies[m.group(2)] = m.group(3)
            if m.group(1):
                public = m.group(2)
    if not public:
        raise SpeechError("the JSGF grammar has no public rule")
    rules: dict[str, list[list[tuple[bool, str]]]] = {}

    def alternatives(tokens: list[str]) -> list[list[tuple[bool, str]]]:
        alts: list[list[tuple[bool, str]]] = []
        for part in _split(tokens, "|"):
            seq: list[tuple[bool, str]] = []
            i = 0
            while i < len(part):
                t = part[i]
                if t in ("(", "["):
                    depth, j = 1, i + 1
                    while depth:
                        depth += {"(": 1, "[": 1, ")": -1, "]": -1}.get(part[j], 0)
                        j += 1
                    name = f"{len(rules)}~group"
                    rules[name] = []
                    rules[name] = alternatives(part[i + 1: j - 1]) + ([[]] if t == "[" else [])
                    seq.append((True, name))
                    i = j
                    continue
                if t == "<NULL>":
                    pass
                elif t.startswith("<"):
                    if t[1:-1] not in bodies:
                        raise SpeechError(f"the JSGF grammar uses an undefined rule {t}")
                    seq.append((True, t[1:-1]))
                else:
                    seq.append((False, t))
                i += 1
            alts.append(seq)
        return alts

    for name, body in bodies.items():
        rules[name] = alternatives(_JSGF_TOKEN.findall(body))
    return rules, public


def compile_jsgf(text: str) -> Automaton:
    """The minimal automaton of the public rule of a JSGF grammar.

    Groups of mutually recursive rules are approximated as Mohri and Nederhof do: for a group N
    and a rule ``A -> a0 B1 a1 ... Bm am`` (``Bi`` in N, the ``ai`` outside it) the automaton has
    paths ``A -a0-> B1``, ``B1' -a1-> B2``, ..., ``Bm' -am-> A'`` (``A -a0-> A'`` when m = 0),
    and rule ``A`` is the language from state ``A`` to state ``A'``: exact when the group is not
    self-embedding (only left or right recursion), a regular superset when it is.
    """
    rules, public = _jsgf_to_cfg(text)
    graph = {n: {s for alt in alts for r, s in alt if r} for n, alts in rules.items()}
    automata: dict[str, Automaton] = {}
    comps = strongly_connected(graph)
    comp_of = {n: id(c) for c in comps for n in c}
    used_outside: dict[int, set[str]] = {}
    for n, refs in graph.items():
        for m in refs:
            if comp_of[m] != comp_of[n]:
                used_outside.setdefault(comp_of[m], set()).add(m)
    for comp in comps:  # Tarjan gives each group after the groups it uses
        recursive = len(comp) > 1 or any(n in graph[n] for n in comp)
        b = _Builder()
        if not recursive:
            (n,) = comp
            start, end = b.state(), b.state()
            for alt in rules[n]:
                b.path(start, alt, end, automata)
            automata[n] = Automaton(start, {end}, b.arcs).compact()
            continue
        enter = {n: b.state() for n in sorted(comp)}
        leave = {n: b.state() for n in sorted(comp)}
        for a in sorted(comp):
            for alt in rules[a]:
                cuts = [i for i, (r, s) in enumerate(alt) if r and s in comp]
                if not cuts:
                    b.path(enter[a], alt, leave[a], automata)
                    continue
                b.path(enter[a], alt[: cuts[0]], enter[alt[cuts[0]][1]], automata)
                for i, j in zip(cuts, cuts[1:], strict=False):
                    b.path(leave[alt[i][1]], alt[i + 1: j], enter[alt[j][1]], automata)
                b.path(leave[alt[cuts[-1]][1]], alt[cuts[-1] + 1:], leave[a], automata)
        for n in comp:
            if n in used_outside.get(id(comp), ()) or n == public:
                automata[n] = Automaton(enter[n], {leave[n]}, b.arcs).compact()
    return automata[public]


def _split(tokens: list[str], sep: str) -> list[list[str]]:
    parts: list[list[str]] = [[]]
    depth = 0
    for t in tokens:
        if t in ("(", "["):
            depth += 1
        elif t in (")", "]"):
            depth -= 1
        if t == sep and depth == 0:
            parts.append([])
        else:
            parts[-1].append(t)
    return parts


_FSGS: dict[int, tuple[Language, int, int, list[tuple]]] = {}


def _fsg_of(lang: Language) -> tuple[int, int, list[tuple]]:
    """The recogniser's finite-state grammar of a language: start, final state and transitions
    (uniform probabilities over each state's arcs); built once per language."""
    cached = _FSGS.get(id(lang))
    if cached is None or cached[0] is not lang:
        auto = compile_jsgf(jsgf(lang))
        cached = _FSGS[id(lang)] = (lang, *_transitions(auto, arc_counts(auto, canonical_commands(lang))))
    return cached[1:]


def _transitions(auto: Automaton, counts: dict[tuple[int, str, int], int] | None) -> tuple[int, int, list[tuple]]:
    """The decoder's finite-state grammar of an automaton: start, final state, transitions.

    No null transitions (pocketsphinx's search loses its way on some of them): a word that can
    end the command goes both to its state and to the one final state. Each arc's probability is
    its count in ``counts`` (the canonical commands of the lexicon), smoothed; uniform over each
    state's arcs without counts."""
    final = auto.size
    transitions: list[tuple] = []
    for q, out in enumerate(auto.arcs):
        arcs = [(d, w) for w, ds in out.items() for d in sorted(ds)]
        arcs += [(final, w) for w, ds in out.items() for d in sorted(ds) if d in auto.finals]
        weights = [(counts or {}).get((q, w, d if d != final else -1), 0) + SMOOTHING for d, w in arcs]
        total = sum(weights)
        for (d, w), weight in zip(arcs, weights, strict=True):
            transitions.append((q, d, weight / total, w))
    transitions.append((final, final, 1.0, "<sil>"))
    return auto.start, final, transitions


_TYPED: dict[int, tuple[Language, int, int, list[tuple]]] = {}


def typed_jsgf(lang: Language, plain: bool = False) -> str:
    """The grammar of the second pass: plain commands typed by their verbs' arguments.

    The first pass's grammar is the regular approximation of the command grammar, which has lost
    the types only the parser checks ("press the mug", "open the kitchen" are in it). This one is
    made from the lexicon alone, a rule per argument type (``the`` and each noun of each thing of
    the type): each verb word with its forms, "for me" after the tasks, "me" before the object of
    a verb that can be for someone ("bring me the milk"), "don't" / "never" before the verbs that
    can be forbidden; an object may be two things ("grab the box and the pen") and be said where it
    is from ("grasp the coffee from the dining table"); each state and
    where things are as facts, "keep ... closed", "... should be cooked", "stay out of" a room the
    robot can be in, "I would like" a thing of a type the lexicon desires; an optional politeness
    before, and one more such command after "and" / "and then" / "then" / "but", in which any
    argument may be "it" ("... and put it on the table"). ``plain``: the earlier grammar, from
    :func:`canonical_commands` only (for the benchmark's comparison)."""
    dictionary = _dictionary()
    vocabulary = lang.vocabulary

    def sayable(text: str) -> bool:
        return all(w in vocabulary and w in dictionary for w in text.split())

    polite = [p for p in ("please", "could you", "can you", "would you") if sayable(p)]
    joins = [j for j in ("and", "and then", "then", "but") if all(w in vocabulary for w in j.split())]
    head = f"[ {' | '.join(polite)} ] " if polite else ""
    if plain:
        sentences = [words for words in canonical_commands(lang, typed=True) if all(w in dictionary for w in words)]
        if not sentences:
            raise SpeechError(f"{lang.world.domain}: no plain command of the lexicon can be said (no pronunciations)")
        tail = f" [ ( {' | '.join(joins)} ) <c> ]" if joins else ""
        return "\n".join(["#JSGF V1.0;", "grammar kejia_typed;", f"public <command> = {head}<c>{tail};",
                          "<c> = " + " | ".join(_factor(sentences)) + ";"]) + "\n"
    world, lex = lang.world, lang.world.lexicon
    rules: dict[str, str] = {}

    def np(t: str, group: bool = False, it: bool = False, a: bool = False) -> str | None:
        """The rule of a noun phrase of type ``t`` (``group``: two things may be named, ``it``: or
        "it", ``a``: "a" as well as "the"), None when nothing of the type can be said."""
        name = f"{re.sub(r'[^A-Za-z0-9_]', '_', t)}_{'g' * group}{'i' * it}{'a' * a}n"
        if name in rules:
            return f"<{name}>" if rules[name] else None
        nouns = list(dict.fromkeys(n for e in world.of_type(t) for n in e.thing.nouns if sayable(n))) if t != "robot" else []
        if not nouns:
            rules[name] = ""
            return None
        det = "( the | a )" if a and sayable("a") else "the"
        alts = " | ".join(_factor([n.split() for n in nouns]))
        body = f"{det} ( {alts} )"
        if group and TYPED_WHERE:  # "grasp the coffee from the dining table"
            places = [f"{PREPOSITIONS[key]} {where}" for key in ("from",) if key in lex.relations
                      for s in lex.relations[key].senses if s.fluent and s.args[0] == t and s.args[1] != "robot"
                      and sayable(PREPOSITIONS[key]) and (where := np(s.args[1]))]
            if places:
                body += f" [ {' | '.join(dict.fromkeys(places))} ]"
        if group and sayable("and"):
            body += f" [ and the ( {alts} ) ]"
        if it and sayable("it"):
            body += " | it"
        rules[name] = body
        return f"<{name}>"

    # two things may be named where a thing that can be somewhere is ("grab the box and the pen")
    movable = {s.args[0] for key in ("on", "in") if key in lex.relations for s in lex.relations[key].senses
               if s.fluent and s.args[0] != "robot"}
    first: list[str] = []
    second: list[str] = []

    def add(words: list[str | None], also_second: bool = True) -> None:
        if all(w is not None and (w.startswith("<") or sayable(w)) for w in words):
            first.append(" ".join(words))  # type: ignore[arg-type]
            if also_second:
                second.append(" ".join(words))  # type: ignore[arg-type]

    for verb in lex.verbs.values():
        for form in verb.forms:
            for word in verb.words:
                for it in (False, True):
                    out: list[str | None] = [word]
                    for i, p in enumerate(form.split()):
                        m = re.fullmatch(r"\{(\d)\}", p)
                        out.append(np(verb.args[int(m.group(1))], group=i == 0 and verb.args[int(m.group(1))] in movable, it=it)
                                   if m else PREPOSITIONS[p])
                    target = second if it else None
                    lines: list[list[str | None]] = []
                    if verb.goal:
                        lines += [out, [*out, "for", "me"]]
                        if verb.for_me and form == "{0}":
                            lines.append([word, "me", out[1]])
                    if verb.constraint_bodies:
                        lines += [["don't", *out], ["never", *out]]
                    for line in lines:
                        if it:
                            if all(w is not None and (w.startswith("<") or sayable(w)) for w in line):
                                target.append(" ".join(line))  # type: ignore[union-attr,arg-type]
                        else:
                            add(line)
    for state in lex.states.values():
        for sense in state.senses:
            if not sense.fluent:
                continue
            subject = "you are" if sense.args[0] == "robot" else np(sense.args[0])
            for w in state.words:
                if sense.args[0] == "robot":
                    add(["you", "are", w])
                    continue
                add([subject, "is", w])
                add([subject, "should", "be", w])
                for keep in ("keep", "leave"):
                    add([keep, subject, w])
    for key, table in lex.relations.items():
        if key not in ("on", "in", "at"):
            continue  # (where a thing is; "the drink is from the hall" is no fact the parser takes)
        for sense in table.senses:
            if not sense.fluent:
                continue
            where = np(sense.args[1])
            if sense.args[0] == "robot":
                add(["you", "are", PREPOSITIONS[key], where])
                if key == "in":
                    for stay in (["stay", "out", "of"], ["keep", "out", "of"]):
                        add([*stay, where])
            else:
                add([np(sense.args[0]), "is", PREPOSITIONS[key], where])
    for t in lex.desire:
        for want in (["i", "would", "like"], ["i", "want"]):
            add([*want, np(t, a=True)])
    if not first:
        raise SpeechError(f"{lang.world.domain}: no plain command of the lexicon can be said (no pronunciations)")
    tail = f" [ ( {' | '.join(joins)} ) <c2> ]" if joins else ""
    lines = ["#JSGF V1.0;", "grammar kejia_typed;", f"public <command> = {head}<c>{tail};",
             "<c> = " + " | ".join(dict.fromkeys(first)) + ";",
             "<c2> = " + " | ".join(dict.fromkeys(first + second)) + ";"]
    lines += [f"<{n}> = {body};" for n, body in rules.items() if body]
    return "\n".join(lines) + "\n"


def _typed_fsg_of(lang: Language) -> tuple[int, int, list[tuple]]:
    """The second pass's finite-state grammar (uniform weights), built once per language."""
    cached = _TYPED.get(id(lang))
    if cached is None or cached[0] is not lang:
        auto = compile_jsgf(typed_jsgf(lang, plain=TYPED_PLAIN))
        smaller = auto.minimise()  # (its rules' automata may have been above compile_jsgf's budget)
        auto = smaller if smaller.size < auto.size else auto
        cached = _TYPED[id(lang)] = (lang, *_transitions(auto, None))
    return cached[1:]


#: The second pass's earlier grammar, the plain commands only (KEJIA_SPEECH_TYPED=plain: for the
#: benchmark's comparison).
TYPED_PLAIN = os.environ.get("KEJIA_SPEECH_TYPED", "") == "plain"
#: Where a thing is, after it ("grasp the coffee from the dining table"), in the typed grammar
#: (KEJIA_SPEECH_TYPED=nowhere leaves it out).
TYPED_WHERE = os.environ.get("KEJIA_SPEECH_TYPED", "") != "nowhere"

#: The weight of an arc no canonical command uses, against 1 for each use.
SMOOTHING = float(os.environ.get("KEJIA_FSG_SMOOTHING", "0.25"))
#: pocketsphinx's language weight: how much the grammar's arc probabilities count (3 pruned
#: whole commands away: "I heard no command" for a third of them; bench/results/speech.md).
LANGUAGE_WEIGHT = float(os.environ.get("KEJIA_FSG_LW", "1.0"))



def canonical_commands(lang: Language, typed: bool = False) -> list[list[str]]:
    """Plain commands made from the lexicon alone, to weigh the recogniser's grammar with: each
    verb word with "the" and each noun of each thing of its argument types ("put the cup in the
    oven"), also after "don't" and "please"; each state and relation as a fact ("the oven is
    open", "the cup is on the table"). Not a corpus of what people say: no tuning to a test set.
    ``typed``: only what the parser understands (a verb that can only be forbidden only after
    "don't" and "never"; "for me" after the tasks), for the second pass's grammar."""
    world, lex = lang.world, lang.world.lexicon
    vocabulary = lang.vocabulary

    def nps(t: str) -> list[str]:
        if t == "robot":
            return []
        return [f"the {n}" for e in world.of_type(t) for n in e.thing.nouns]

    out: list[str] = []
    for verb in lex.verbs.values():
        for form in verb.forms:
            parts = form.split()
            for word in verb.words:
                slots = [nps(t) for t in verb.args]
                for combo in itertools.islice(itertools.product(*slots), 200):
                    words = [word]
                    for p in parts:
                        m = re.fullmatch(r"\{(\d)\}", p)
                        words.append(combo[int(m.group(1))] if m else PREPOSITIONS[p])
                    base = " ".join(words)
                    if not typed:
                        out += [base, f"don't {base}" if verb.constraint_bodies else base, f"please {base}"]
                        continue
                    if verb.goal:
                        out += [base, f"{base} for me"]
                    if verb.constraint_bodies:
                        out += [f"don't {base}", f"never {base}"]
    for kind, table in (("state", lex.states), ("relation", lex.relations)):
        for state in table.values():
            if typed and kind == "relation" and state.key not in ("on", "in", "at"):
                continue  # (where a thing is; "the drink is from the hall" is no fact the parser takes)
            for sense in state.senses:
                if not sense.fluent:
                    continue
                subjects = ["you"] if sense.args[0] == "robot" else nps(sense.args[0])
                if kind == "state":
                    out += [f"{s} is {w}" for s in subjects for w in state.words]
                else:
                    cop = "are" if sense.args[0] == "robot" else "is"
                    out += [f"{s} {cop} {PREPOSITIONS[state.key]} {o}" for s in subjects for o in nps(sense.args[1])]
    return [s.split() for s in dict.fromkeys(out) if all(w in vocabulary for w in s.split())]


def arc_counts(auto: Automaton, sentences: list[list[str]]) -> dict[tuple[int, str, int], int]:
    """How often each arc ``(state, word, next)`` is used by the sentences the automaton accepts
    (``next`` -1: the word ends the sentence)."""
    counts: dict[tuple[int, str, int], int] = {}
    for words in sentences:
        if not auto.accepts(words):
            continue
        q = auto.start
        path = []
        for i, w in enumerate(words):
            ds = sorted(auto.arcs[q].get(w, ()))
            if not ds:
                path = []
                break
            d = ds[0]
            last = i == len(words) - 1
            path.append((q, w, -1 if last and d in auto.finals else d))
            q = d
        for arc in path:
            counts[arc] = counts.get(arc, 0) + 1
    return counts


#: The typed grammar's search beams: pocketsphinx's defaults prune every path to the final state
#: on a third of the utterances it is searched for ("Final result does not match the grammar",
#: no hypothesis: "grab the bottle" by en-gb at 140 wpm); these keep them (bench/results/speech.md).
TYPED_BEAMS = {"beam": 1e-80, "wbeam": 1e-60, "pbeam": 1e-80}

_DECODERS: dict[tuple[int, bool], tuple[Language, object, str]] = {}


def _decoder(lang: Language, typed: bool = False):
    """The decoder of a language's command grammar (``typed``: the second pass's grammar of plain
    typed commands), made once per process and language. Its cepstral mean is set back to the
    same value and its feature extraction made anew before each utterance (:func:`_search`), so
    that it carries nothing over from an earlier utterance: same file, same words, the same as a
    fresh decoder's (0.1 s instead of 1 s to make one)."""
    cached = _DECODERS.get((id(lang), typed))
    if cached is not None and cached[0] is lang:
        return cached[1], cached[2]
    from pocketsphinx import Decoder

    model = _model_dir()
    start, final, transitions = _typed_fsg_of(lang) if typed else _fsg_of(lang)
    decoder = Decoder(
        hmm=str(model / "en-us" / "en-us"),
        dict=str(model / "en-us" / "cmudict-en-us.dict"),
        lm=None,
        samprate=float(SAMPLE_RATE),
        lw=LANGUAGE_WEIGHT,  # the arcs' probabilities: a weak language model over the grammar
        wip=1e-10,  # few inserted words (synthetic speech ends in silence the search fills otherwise)
        bestpath=False,  # the lattice search after the grammar search takes minutes on this grammar
        loglevel="FATAL",
        **(TYPED_BEAMS if typed else {}),
    )
    decoder.add_fsg("kejia", decoder.create_fsg("kejia", start, final, transitions))
    decoder.activate_search("kejia")
    cmn = decoder.get_cmn()
    _DECODERS[(id(lang), typed)] = (lang, decoder, cmn)
    return decoder, cmn


def recognise(wav_path: str | Path, domain: str | Path, instance: str | Path | None = None) -> str:
    """The command heard in a WAV file (16 kHz mono 16-bit is best), as words of the grammar.

    Raises:
        SpeechError: the file cannot be read, or nothing in it matched a command.
    """
    return heard(recognition(wav_path, domain, instance), wav_path, domain)


def heard(found: Recognition, wav_path: str | Path, domain: str | Path) -> str:
    """The words of a :class:`Recognition`, or the :class:`SpeechError` of hearing none."""
    if not found.text and found.first_doubted:
        raise SpeechError(f'{wav_path}: not sure what I heard ("{found.first}", or "{found.checks[0]}")')
    if not found.text:
        raise SpeechError(f"{wav_path}: I heard no command (nothing matched the grammar of {domain})")
    return found.text


@dataclass
class Recognition:
    """The passes of one recognition: the first (the command grammar), and the second (the typed
    plain commands, searched only when the first's words mean nothing), with their decoder scores
    (log, per 10 ms frame) and whether their words mean something; ``checks``: what the first
    pass heard in the same samples a little faster (:data:`CHECKS`), and ``first_doubted``
    whether one of them means something else (then the second pass is searched too, and decides);
    ``votes``: what the typed grammar heard in the samples a little slower (:data:`VOTES`), and
    ``votes_agree`` whether each of them means what ``typed`` means. ``text`` is what is heard
    ("": nothing sure enough to act on)."""

    first: str
    first_score: float
    first_means: bool
    typed: str = ""
    typed_score: float | None = None
    typed_means: bool = False
    frames: int = 0
    votes: list[str] = field(default_factory=list)
    votes_agree: bool = True
    checks: list[str] = field(default_factory=list)
    first_doubted: bool = False

    @property
    def unsure(self) -> bool:
        """What is heard comes from the second pass: the first pass's words meant nothing, and the
        typed grammar fits any sound to some command (it heard "never open the oven" as "can you
        open the oven"): a listener asks back before acting on it (``kejia run --listen``)."""
        return self.text != self.first

    @property
    def text(self) -> str:
        if self.first_means and not self.first_doubted:
            return self.first
        if (SECOND_PASS and self.typed and self.typed_means and self.votes_agree
                # a "don't" or "never" heard is not given up for a plain command
                and _negations(self.first) <= _negations(self.typed)):
            return self.typed
        # the same sound a little slower or faster is another command: not sure of any
        return "" if self.first_means else self.first


_NEGATIONS = frozenset({"don't", "never", "not", "no", "nothing"})
_KEEP_OUT = re.compile(r"\b(?:stay|keep|remain) (?:out of|away from)\b")


def _negations(text: str) -> int:
    """The negations in words heard: "don't", "never", ..., and "stay out of" (a constraint too)."""
    return sum(w in _NEGATIONS for w in text.split()) + len(_KEEP_OUT.findall(text))


#: The second pass's votes: the samples resampled by these factors (1.04: played at 16 kHz, 4 %
#: slower and lower) are searched in the typed grammar as well, and what it heard first is taken
#: only if each of them means the same (KEJIA_SPEECH_VOTES="" turns them off, "0.96,1.04" adds a
#: faster one: on the tuning set that only refused more; bench/results/speech.md).
VOTES = tuple(float(f) for f in os.environ.get("KEJIA_SPEECH_VOTES", "1.04").replace(",", " ").split())


#: The first pass's checks: the samples resampled by these factors (0.96: 4 % faster and higher)
#: are searched in the command grammar too when the first pass's words mean something; if what is
#: heard there means something else, the second pass decides, and nothing is taken without it
#: (en-us: "could you make popcorn for me" heard "could you lift popcorn for me", 4 % faster
#: "could you make popcorn for me"). KEJIA_SPEECH_CHECKS="" turns them off.
CHECKS = tuple(float(f) for f in os.environ.get("KEJIA_SPEECH_CHECKS", "0.96").replace(",", " ").split())


def perturbed(samples: np.ndarray, factor: float) -> np.ndarray:
    """The samples resampled to ``factor`` times as many (at the same rate: slower and lower
    above 1, faster and higher below), 16-bit."""
    out = resample(samples.astype(np.float64), SAMPLE_RATE, int(round(SAMPLE_RATE * factor)))
    return np.clip(np.round(out), -32768, 32767).astype("<i2")


def recognition(wav_path: str | Path, domain: str | Path, instance: str | Path | None = None) -> Recognition:
    """Both passes of :func:`recognise` (for the benchmark)."""
    from kejia_bt.nlu import language

    lang = language(domain, instance)
    raw = read_wav(wav_path)
    samples = _dithered(raw)
    frames = max(1, len(samples) // 160)
    text, score = _search(lang, samples)
    out = Recognition(text, score / frames, bool(text) and _means_something(text, domain, instance), frames=frames)
    if SECOND_PASS and out.first_means and CHECKS:
        meaning = _meaning(text, domain, instance)
        for factor in CHECKS:
            check, _ = _search(lang, _dithered(perturbed(raw, factor)))
            out.checks.append(check)
            other = _meaning(check, domain, instance) if check else ("nothing",)
            out.first_doubted = out.first_doubted or other not in (meaning, ("nothing",))
    if SECOND_PASS and (not out.first_means or out.first_doubted):
        # the words heard mean nothing (untyped: "press the mug"), or not surely: search again among
        # the plain commands typed by their verbs' arguments, and take what it hears if that means something
        typed, score = _search(lang, samples, typed=True)
        out.typed, out.typed_score = typed, score / frames
        out.typed_means = bool(typed) and _means_something(typed, domain, instance)
        if out.typed_means and VOTES:
            meaning = _meaning(typed, domain, instance)
            for factor in VOTES:
                vote, _ = _search(lang, _dithered(perturbed(raw, factor)), typed=True)
                out.votes.append(vote)
                if out.votes_agree and (not vote or _meaning(vote, domain, instance) != meaning):
                    out.votes_agree = False
    return out


#: Whether a first hypothesis that means nothing is searched again in the typed grammar
#: (:func:`typed_jsgf`; KEJIA_SPEECH_SECOND_PASS=0 turns it off, for the benchmark's comparison).
SECOND_PASS = os.environ.get("KEJIA_SPEECH_SECOND_PASS", "1") != "0"


def _search(lang: Language, samples: np.ndarray, typed: bool = False) -> tuple[str, float]:
    """The words the decoder hears in the samples, and its score (log, 0 when it hears none)."""
    decoder, cmn = _decoder(lang, typed)
    decoder.reinit_feat()  # (the noise and mean estimates of the front end: as a fresh decoder's)
    decoder.set_cmn(cmn)
    decoder.start_utt()
    decoder.process_raw(samples.tobytes(), no_search=False, full_utt=True)
    decoder.end_utt()
    best = decoder.hyp()
    if best is None:
        return "", 0.0
    # pocketsphinx's Python hypothesis score is the probability (logmath.exp of the log score)
    score = np.log(best.score) / np.log(1.0001) if best.score > 0 else 0.0
    return " ".join(best.hypstr.split()), float(score)


def _meaning(text: str, domain, instance) -> tuple:
    """What words heard mean, to compare: their ASP, or (ambiguous) the words themselves."""
    from kejia_bt.nlu import parse_command
    from kejia_bt.nlu.errors import AmbiguousReferenceError, NLUError

    try:
        return tuple(i.asp for i in parse_command(text, domain, instance).items)
    except AmbiguousReferenceError:
        return ("ambiguous", text)
    except NLUError:
        return ("nothing",)


def _means_something(text: str, domain, instance) -> bool:
    """Whether words heard are a command the parser understands (or one it would ask about)."""
    from kejia_bt.nlu import parse_command
    from kejia_bt.nlu.errors import AmbiguousReferenceError, NLUError

    try:
        parse_command(text, domain, instance)
    except AmbiguousReferenceError:
        return True
    except NLUError:
        return False
    return True


def understand(wav_path: str | Path, domain: str | Path, instance: str | Path | None = None):
    """Recognise a spoken command and parse it: a :class:`kejia_bt.nlu.Command`."""
    from kejia_bt.nlu import parse_command

    return parse_command(recognise(wav_path, domain, instance), domain, instance)
