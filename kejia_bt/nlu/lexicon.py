"""The lexicon: the words of a domain's command language, read from a sidecar TOML file.

A domain ``domains/kitchen.lp`` has its words in ``domains/kitchen.lexicon.toml``: the things
(nouns and adjectives for the constants of its instances), the verbs (each one meaning: its
words, the shape of its arguments, the goal fluents it achieves and the action it names), the
states that adjectives and prepositions describe. What a fact replaces is not in the lexicon:
the domain's own state constraints decide it (:meth:`World.nearest`). The grammar
(:mod:`kejia_bt.nlu.grammar`) holds only the domain-independent part of English (determiners,
prepositions, "don't", "could you", conjunctions); a new domain gets a command language by
writing a lexicon, without Python. ``kejia_bt/nlu/LEXICON.md`` documents the format.

Why TOML (and not YAML, nor ASP facts in a ``.lp`` sidecar):

* it is read by the standard library (``tomllib``, Python 3.11; ``tomli`` on 3.10), so the
  lexicon adds no dependency, where YAML needs PyYAML;
* it has no implicit typing: in YAML 1.1 the words ``on``, ``off``, ``yes`` and ``no`` — all of
  them words of this command language — silently become booleans;
* a lexicon is a table of phrases and templates (``"put {0} in {1}"``, ``"door_open({0})"``),
  which ASP would have to quote everywhere and which would then be ground as part of the domain
  program; kept apart, the domain stays plain ASP and clingo never sees the words.

The world a command is understood in comes from the domain and an instance (the lexicon may name
a default instance): which constants exist and of which type (``[types]`` maps a type to an
ASP atom of the grounded base program), the static facts, the fluents and actions, and the
initial state. An instance constant that the lexicon does not describe gets words from its name
(``red_cup``: the noun "cup", the adjective "red").
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import clingo

from kejia_bt.errors import DomainError
from kejia_bt.planning.program import MessageLog
from kejia_bt.planning.repair import StateRepair
from kejia_bt.planning.state import WorldState

#: Preposition classes of the core grammar (kejia_bt/nlu/grammar.py) that verb forms and
#: relations may name, with the words a paraphrase uses for each.
PREPOSITIONS = {
    "in": "in",
    "on": "on",
    "to": "to",
    "from": "from",
    "out_of": "out of",
    "at": "at",
    "of": "of",
    "through": "through",
}

#: Types every domain has: the robot itself ("you") and nothing else.
BUILTIN_TYPES = ("robot",)
ROBOT = "robot"

_SLOT = re.compile(r"\{(\d)\}")
_WORD = re.compile(r"^[a-z][a-z0-9']*(?: [a-z][a-z0-9']*)*$")
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def fill(template: str, args: Iterable[str]) -> str:
    """``"on({0},{1})"`` with ``("cup", "table")`` -> ``"on(cup,table)"``."""
    values = list(args)
    return _SLOT.sub(lambda m: values[int(m.group(1))], template)


def slots(template: str) -> set[int]:
    return {int(m) for m in _SLOT.findall(template)}


def plural(noun: str) -> str:
    """English plural of a (possibly multi-word) noun: the last word inflects."""
    head, _, last = noun.rpartition(" ")
    if re.search(r"(s|x|z|ch|sh)$", last):
        last += "es"
    elif re.search(r"[^aeiou]y$", last):
        last = last[:-1] + "ies"
    else:
        last += "s"
    return f"{head} {last}".strip()


def gerund(verb: str) -> str:
    """``put`` -> ``putting``, ``open`` -> ``opening``, ``pick up`` -> ``picking up``."""
    first, _, rest = verb.partition(" ")
    if first.endswith("ie"):
        first = first[:-2] + "ying"
    elif first.endswith("e") and not first.endswith(("ee", "ye", "oe")) and len(first) > 2:
        first = first[:-1] + "ing"
    elif re.fullmatch(r"[^aeiou]*[aeiou][^aeiouwxy]", first):  # one syllable, CVC: put, grab
        first = first + first[-1] + "ing"
    else:
        first += "ing"
    return f"{first} {rest}".strip()


@dataclass(frozen=True)
class Pattern:
    """A fluent or static atom with placeholders ``{0}``, variables (``V``) and ``_``."""

    text: str

    def instantiate(self, args: Iterable[str]) -> str:
        return fill(self.text, args)


@dataclass
class Thing:
    """Words for one constant."""

    const: str
    nouns: list[str]
    adjectives: list[str] = field(default_factory=list)
    plurals: list[str] = field(default_factory=list)
    name: str = ""
    declared: bool = True  # False: words made from the constant's name

    @property
    def display(self) -> str:
        return self.name or f"the {' '.join([*self.adjectives[:1], self.nouns[0]])}"


@dataclass
class Verb:
    """One meaning of a verb: words, forms, argument types and what it means in the domain."""

    key: str
    words: list[str]
    forms: list[str]
    args: list[str]
    goal: list[str] = field(default_factory=list)
    for_me: list[str] = field(default_factory=list)
    where: str = ""
    action: str = ""
    forbid: list[str] = field(default_factory=list)  # constraint bodies; empty: occurs(action,t)
    say: str = ""
    gerunds: list[str] = field(default_factory=list)

    @property
    def constraint_bodies(self) -> list[str]:
        """The bodies of "don't ...": the ``forbid`` templates, else ``occurs(ACTION,t)``."""
        return self.forbid or ([f"occurs({self.action},t)"] if self.action else [])

    def paraphrase(self, names: list[str]) -> str:
        if self.say:
            return fill(self.say, names)
        form = self.forms[0]
        words = [names[int(m.group(1))] if (m := _SLOT.fullmatch(w)) else PREPOSITIONS.get(w, w) for w in form.split()]
        return " ".join([self.words[0], *words])


@dataclass
class StateSense:
    """What a state adjective or a preposition means for arguments of given types."""

    args: list[str]
    fluent: str = ""  # a fluent template: the state can be a fact, a goal, a constraint
    static: list[str] = field(default_factory=list)  # static templates (any of them): only restricts
    say: str = ""
    where: str = ""  # binds the upper-case variables of ``fluent`` from static atoms ("on({0},P)", "place(P,{1})")


@dataclass
class State:
    """A state adjective (``open``) or a relation named by a preposition class (``on``)."""

    key: str
    words: list[str]  # adjectives; empty for relations
    senses: list[StateSense]
    say: str = ""  # predicate words for paraphrases: "open", "on {1}"


@dataclass
class Lexicon:
    path: Path
    instance: Path | None
    types: dict[str, str]
    things: dict[str, Thing]
    verbs: dict[str, Verb]
    states: dict[str, State]  # adjectives
    relations: dict[str, State]  # by preposition class
    desire: dict[str, str]  # type -> verb key ("I want the coffee")
    stands_for: dict[str, dict[str, str]] = field(default_factory=dict)  # type -> other type -> "food({0},X)"
    lines: dict[str, int] = field(default_factory=dict)

    def where(self, key: str, text: str = "") -> str:
        """``file:line`` of a table or key of the lexicon (for messages): the line of ``key``
        (``verbs.open.goal``, else its table's), or the first line of that table holding ``text``."""
        parts = key.split(".")
        found = next((self.lines[k] for k in (".".join(parts[:n]) for n in range(len(parts), 0, -1)) if k in self.lines), 1)
        if text:
            table = self.lines.get(".".join(parts[:2]), found)
            try:
                lines = self.path.read_text(encoding="utf-8").splitlines()
            except (OSError, UnicodeDecodeError):
                lines = []
            for n in range(table, len(lines) + 1):
                if n > table and lines[n - 1].lstrip().startswith("["):
                    break
                if text in lines[n - 1]:
                    return f"{self.path}:{n}"
        return f"{self.path}:{found}"


def lexicon_path(domain: str | Path) -> Path:
    """The lexicon of a domain: ``kitchen.lp`` -> ``kitchen.lexicon.toml`` beside it."""
    domain = Path(domain)
    return domain.with_name(domain.stem + ".lexicon.toml")


def _header_lines(text: str) -> dict[str, int]:
    lines: dict[str, int] = {}
    table = ""
    for i, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if m := re.match(r"^\[\[?\s*([^\]]+?)\s*\]\]?", s):
            table = m.group(1).replace('"', "")
            lines.setdefault(table, i)
        elif m := re.match(r'^"?([A-Za-z0-9_(),{} ]+?)"?\s*=', s):
            lines.setdefault(f"{table}.{m.group(1)}" if table else m.group(1), i)
    return lines


#: The keys each table of a lexicon may have (anything else is a located error, with close matches).
_TOP = ("domain", "types", "things", "verbs", "states", "relations", "stands_for", "desire")
_KEYS = {
    "domain": ("instance",),
    "things": ("nouns", "plurals", "adjectives", "name"),
    "verbs": ("words", "forms", "args", "goal", "for_me", "where", "action", "forbid", "say", "gerunds"),
    "states": ("words", "senses", "say"),
    "relations": ("senses", "say"),
    "senses": ("args", "fluent", "static", "say", "where"),
}
_RETIRED = {
    "fluents": "is not read any more: what a fact replaces follows from the domain's own state constraints "
               "(its #program check(t) part); delete the table",
}


class _Reader:
    """Typed access to the TOML data with located one-line errors."""

    def only(self, table: dict, allowed: tuple[str, ...], where: str) -> None:
        """Fail on a key of ``table`` that is not ``allowed`` (a typo would otherwise be ignored)."""
        from kejia_bt.errors import close_matches

        for key in table:
            if key in allowed:
                continue
            name = f"{where}.{key}" if where else key
            if not where and key in _RETIRED:
                raise self.fail(name, f"[{key}] {_RETIRED[key]}")
            hint = close_matches(key, list(allowed)) or f"; the keys here: {', '.join(allowed)}"
            raise self.fail(name, f"unknown key {key!r}{hint}")

    def __init__(self, path: Path, lines: dict[str, int]) -> None:
        self.path = path
        self.lines = lines

    def fail(self, key: str, message: str) -> DomainError:
        line = self.lines.get(key) or self.lines.get(key.rpartition(".")[0]) or 1
        return DomainError(f"{self.path}:{line}: {key}: {message}")

    def strings(self, table: dict, key: str, where: str, *, required: bool = False, words: bool = False) -> list[str]:
        value = table.get(key, [])
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(f"{where}.{key}", "must be a string or a list of strings")
        if required and not value:
            raise self.fail(f"{where}.{key}", "must not be empty")
        out = []
        for v in value:
            v = " ".join(v.lower().split()) if words else v.strip()
            if words and not _WORD.match(v):
                raise self.fail(f"{where}.{key}", f"{v!r} is not a word or phrase (lower-case letters, digits, apostrophes)")
            out.append(v)
        return out

    def string(self, table: dict, key: str, where: str) -> str:
        value = table.get(key, "")
        if not isinstance(value, str):
            raise self.fail(f"{where}.{key}", "must be a string")
        return value.strip()

    def table(self, data: dict, key: str, where: str = "") -> dict:
        value = data.get(key, {})
        if not isinstance(value, dict):
            raise self.fail(f"{where}{key}", "must be a table")
        return value


def load_lexicon(path: str | Path) -> Lexicon:
    """Read and check a lexicon file.

    Raises:
        DomainError: ``file:line: key: what is wrong`` for a missing file, bad TOML, an unknown
            type or preposition, a template slot without an argument.
    """
    path = Path(path)
    if not path.is_file():
        raise DomainError(f"{path}: no such lexicon (a domain's words live beside it, see kejia_bt/nlu/LEXICON.md)")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        column = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise DomainError(f"{path}:{line}:{column}: not UTF-8 (byte 0x{raw[exc.start]:02x}); a lexicon is UTF-8 text "
                          "(save it so, e.g. iconv -f latin1 -t utf-8)") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        message = str(exc)
        if m := re.search(r"\s*\(at line (\d+), column (\d+)\)$", message):
            raise DomainError(f"{path}:{m.group(1)}:{m.group(2)}: {message[:m.start()]} (TOML)") from None
        if m := re.search(r"\s*\(at end of document\)$", message):
            raise DomainError(f"{path}:{text.count(chr(10)) + 1}: {message[:m.start()]} at the end (TOML)") from None
        raise DomainError(f"{path}: {message} (TOML)") from None
    lines = _header_lines(text)
    r = _Reader(path, lines)
    r.only(data, _TOP, "")

    domain = r.table(data, "domain")
    r.only(domain, _KEYS["domain"], "domain")
    instance = r.string(domain, "instance", "domain")
    types = {}
    for name, atom in r.table(data, "types").items():
        if not isinstance(atom, str) or not _NAME.match(name):
            raise r.fail(f"types.{name}", "a type maps a lower-case name to an ASP atom such as \"object(X)\"")
        tname, targs = _pattern(atom)
        if not _NAME.match(tname) or "X" not in targs:
            raise r.fail(f"types.{name}", f"{atom!r} is not an atom with an X (the thing of this type), such as \"object(X)\"")
        types[name] = atom.strip()
    known_types = {*types, *BUILTIN_TYPES}

    def check_types(args: list[str], where: str) -> None:
        for t in args:
            if t not in known_types:
                raise r.fail(where, f"unknown type {t!r}; types: {', '.join(sorted(known_types))}")

    def check_template(template: str, n: int, where: str) -> None:
        bad = [s for s in slots(template) if s >= n]
        if bad:
            raise r.fail(where, f"{template!r} uses {{{bad[0]}}} but there are only {n} argument(s)")

    things = {}
    for const, entry in r.table(data, "things").items():
        where = f"things.{const}"
        if not _NAME.match(const) or not isinstance(entry, dict):
            raise r.fail(where, "a thing is a table under the ASP constant it names")
        r.only(entry, _KEYS["things"], where)
        nouns = r.strings(entry, "nouns", where, required=True, words=True)
        plurals = r.strings(entry, "plurals", where, words=True) or [plural(n) for n in nouns]
        things[const] = Thing(
            const, nouns, r.strings(entry, "adjectives", where, words=True), plurals, r.string(entry, "name", where)
        )

    verbs = {}
    for key, entry in r.table(data, "verbs").items():
        where = f"verbs.{key}"
        if not _NAME.match(key) or not isinstance(entry, dict):
            raise r.fail(where, "a verb is a table under a lower-case name")
        r.only(entry, _KEYS["verbs"], where)
        args = r.strings(entry, "args", where)
        check_types(args, f"{where}.args")
        forms = r.strings(entry, "forms", where) or ["{0}"]
        for form in forms:
            parts = form.split()
            slot_parts = [p for p in parts if _SLOT.fullmatch(p)]
            preps = [p for p in parts if not _SLOT.fullmatch(p)]
            shape = " ".join("S" if _SLOT.fullmatch(p) else "P" for p in parts)
            if shape not in ("S", "S P S", "P S") or [int(p[1]) for p in slot_parts] != list(range(len(args))):
                raise r.fail(f"{where}.forms", f"{form!r}: a form is \"{{0}}\", \"{{0}} PREP {{1}}\" or \"PREP {{0}}\" with one slot per argument")
            for p in preps:
                if p not in PREPOSITIONS:
                    raise r.fail(f"{where}.forms", f"unknown preposition class {p!r}; classes: {', '.join(PREPOSITIONS)}")
        verb = Verb(
            key,
            r.strings(entry, "words", where, required=True, words=True),
            forms,
            args,
            r.strings(entry, "goal", where),
            r.strings(entry, "for_me", where),
            r.string(entry, "where", where),
            r.string(entry, "action", where),
            r.strings(entry, "forbid", where),
            r.string(entry, "say", where),
            r.strings(entry, "gerunds", where, words=True),
        )
        for name in ("goal", "for_me", "action", "forbid", "say"):
            for template in getattr(verb, name) if isinstance(getattr(verb, name), list) else [getattr(verb, name)]:
                check_template(template, len(args), f"{where}.{name}")
        if not (verb.goal or verb.constraint_bodies):
            raise r.fail(where, "a verb needs a goal (what it makes true) or an action/forbid (what 'don't' forbids)")
        verbs[key] = verb

    def read_senses(entry: dict, where: str, arity: int) -> list[StateSense]:
        raw = entry.get("senses", [])
        if not isinstance(raw, list) or not raw or not all(isinstance(s, dict) for s in raw):
            raise r.fail(f"{where}.senses", "must be a non-empty list of tables {args = [...], fluent = \"...\"}")
        senses = []
        for i, s in enumerate(raw):
            w = f"{where}.senses[{i}]"
            r.only(s, _KEYS["senses"], w)
            args = r.strings(s, "args", w)
            if len(args) != arity:
                raise r.fail(w, f"needs {arity} argument type(s), has {len(args)}")
            check_types(args, f"{w}.args")
            sense = StateSense(args, r.string(s, "fluent", w), r.strings(s, "static", w), r.string(s, "say", w),
                               r.string(s, "where", w))
            if not (sense.fluent or sense.static):
                raise r.fail(w, "needs a fluent (or a static atom) template")
            for template in [sense.fluent, *sense.static, sense.where]:
                check_template(template, arity, w)
            senses.append(sense)
        return senses

    states = {}
    for key, entry in r.table(data, "states").items():
        where = f"states.{key}"
        if not _NAME.match(key) or not isinstance(entry, dict):
            raise r.fail(where, "a state is a table under a lower-case name")
        r.only(entry, _KEYS["states"], where)
        states[key] = State(key, r.strings(entry, "words", where, required=True, words=True), read_senses(entry, where, 1),
                            r.string(entry, "say", where))
    relations = {}
    for key, entry in r.table(data, "relations").items():
        where = f"relations.{key}"
        if key not in PREPOSITIONS or not isinstance(entry, dict):
            raise r.fail(where, f"a relation is named by a preposition class: {', '.join(PREPOSITIONS)}")
        r.only(entry, _KEYS["relations"], where)
        relations[key] = State(key, [], read_senses(entry, where, 2), r.string(entry, "say", where))

    desire = {}
    for t, key in r.table(data, "desire").items():
        check_types([t], f"desire.{t}")
        if key not in verbs:
            raise r.fail(f"desire.{t}", f"unknown verb {key!r}")
        desire[t] = key

    stands_for: dict[str, dict[str, str]] = {}
    for t, entry in r.table(data, "stands_for").items():
        where = f"stands_for.{t}"
        check_types([t], where)
        if not isinstance(entry, dict):
            raise r.fail(where, 'a table {OTHER_TYPE = "atom({0},X)"}: a thing of this type stands for the X of the other type')
        for other, template in entry.items():
            check_types([other], f"{where}.{other}")
            if not isinstance(template, str) or "X" not in _pattern(template)[1] or slots(template) != {0}:
                raise r.fail(f"{where}.{other}", f'{template!r} is not an atom with {{0}} (this thing) and X (the other), such as "food({{0}},X)"')
            stands_for.setdefault(t, {})[other] = template.strip()

    inst = (path.parent / instance) if instance else None
    return Lexicon(path, inst, types, things, verbs, states, relations, desire, stands_for=stands_for, lines=lines)


# --- the world: domain + instance, grounded -----------------------------------------------------


def _pattern(atom: str) -> tuple[str, list[str]]:
    """``"button(X,_)"`` -> ``("button", ["X", "_"])``."""
    name, _, rest = atom.partition("(")
    args = [a.strip() for a in rest.rstrip(")").split(",")] if rest else []
    return name.strip(), args


def match(pattern: str, symbol: clingo.Symbol, binding: dict[str, str] | None = None) -> dict[str, str] | None:
    """Match a ground symbol against ``name(A,_,c)`` (upper case: variables, ``_``: anything)."""
    name, args = _pattern(pattern)
    if symbol.type != clingo.SymbolType.Function or symbol.name != name or len(symbol.arguments) != len(args):
        return None
    out = dict(binding or {})
    for a, s in zip(args, symbol.arguments, strict=True):
        text = str(s)
        if a == "_":
            continue
        if a[:1].isupper():
            if out.setdefault(a, text) != text:
                return None
        elif a != text:
            return None
    return out


def match_text(pattern: str, fluent: str) -> dict[str, str] | None:
    try:
        return match(pattern, clingo.parse_term(fluent))
    except RuntimeError:
        return None


@dataclass
class Entity:
    const: str
    types: frozenset[str]
    thing: Thing

    @property
    def name(self) -> str:
        return self.thing.display


@dataclass
class World:
    """What a command is understood against: the lexicon, the things and the domain's facts."""

    lexicon: Lexicon
    domain: Path
    instance: Path | None
    entities: dict[str, Entity]
    statics: list[clingo.Symbol]
    fluents: frozenset[str]
    actions: frozenset[str]
    initial: frozenset[str]

    _repair: StateRepair | None = field(default=None, repr=False, compare=False)
    _together: dict[frozenset[str], bool] = field(default_factory=dict, repr=False, compare=False)

    def nearest(self, state: Iterable[str], keep: Iterable[str], drop: Iterable[str] = ()) -> frozenset[str] | None:
        """The state nearest to ``state`` in which every fluent of ``keep`` holds (and none of
        ``drop``), by the domain's own state constraints (what a told fact excludes is removed,
        what it needs is added); None when the domain allows no such state."""
        if self._repair is None:
            self._repair = StateRepair(self.static_statements())
        found = self._repair.nearest(WorldState(frozenset(state)), keep=keep, drop=drop)
        return None if found is None else found.fluents

    def together(self, fluents: Iterable[str]) -> bool:
        """Whether some state of the domain has all of ``fluents`` at once."""
        key = frozenset(fluents)
        if key not in self._together:
            self._together[key] = self.nearest((), key) is not None
        return self._together[key]

    def entails(self, fluents: Iterable[str], fluent: str) -> bool:
        """Whether every state of the domain with all of ``fluents`` has ``fluent`` too
        (``robot_at(sofa)`` entails ``robot_in(living)``)."""
        fluents = frozenset(fluents)
        return fluent in fluents or self.nearest((), fluents, [fluent]) is None

    def static_statements(self) -> list:
        """The domain's statements and the instance's static part (no initial state, no goals)."""
        from kejia_bt.planning.program import parse_file, split_instance

        statements = parse_file(self.domain)
        if self.instance is not None:
            statements += split_instance(parse_file(self.instance)).static
        return statements

    def of_type(self, t: str) -> list[Entity]:
        return [e for e in self.entities.values() if t in e.types]

    def static_holds(self, pattern: str) -> bool:
        return any(match(pattern, s) is not None for s in self.statics)

    def lookup(self, pattern: str) -> list[dict[str, str]]:
        """All bindings of the variables of ``pattern`` among the static facts."""
        return [b for s in self.statics if (b := match(pattern, s)) is not None]

    def looks(self, entity: Entity) -> list[str]:
        """What ``entity`` looks like: the first word of each attribute of the lexicon (a state
        with ``static`` senses: "red", "big") that the static facts say of it (``colour(cup,red)``,
        the instance's or the perceived ones), in the lexicon's order."""
        return [state.words[0] for state in self.lexicon.states.values() if state.words and any(
            s.static and s.args[0] in entity.types and any(self.static_holds(fill(st, [entity.const])) for st in s.static)
            for s in state.senses)]

    def named(self) -> World:
        """The world with its things named by what they look like where their name would not
        describe them: a thing whose words come from its constant (``spare_cup``) is "the red
        cup" when it is seen red, not "the spare cup"; a thing the lexicon names by its noun
        alone ("the cup") is "the blue cup" when another thing here is a cup too and the colour
        tells them apart. Other names (``name = "the door between ..."``) are kept."""
        things = [e for e in self.entities.values() if e.const != ROBOT]
        looks = {e.const: self.looks(e) for e in things}
        entities = dict(self.entities)
        for e in things:
            thing = self.lexicon.things.get(e.const) or _derived(e.const)  # as written, not as named before
            others = [o for o in things if o is not e and set(o.thing.nouns) & set(thing.nouns)]
            telling = [w for w in looks[e.const] if all(w not in looks[o.const] for o in others)]
            if thing.declared:  # its own name, unless that is its bare noun and another thing has it too
                word = telling[0] if others and telling and thing.display in {f"the {n}" for n in thing.nouns} else None
            else:  # the words of its constant only when what it looks like does not tell it apart
                word = telling[0] if telling else looks[e.const][0] if looks[e.const] and not others else None
            if word is not None:
                thing = replace(thing, name=f"the {word} {thing.nouns[0]}")
            entities[e.const] = Entity(e.const, e.types, thing)
        return replace(self, entities=entities)


def _derived(const: str) -> Thing:
    words = [w for w in const.split("_") if w]
    noun = words[-1] if words and words[-1].isalpha() else const.replace("_", " ")
    adjectives = [w for w in words[:-1] if w.isalpha()]
    return Thing(const, [noun], adjectives, [plural(noun)], declared=False)


def _ground(domain: Path, instance: Path | None) -> list[clingo.Symbol]:
    from kejia_bt.planning.program import add_statements, parse_file

    log = MessageLog()
    ctl = clingo.Control(["--warn=none"], logger=log)
    try:
        statements = parse_file(domain) + (parse_file(instance) if instance else [])
        add_statements(ctl, statements)
        ctl.ground([("base", [])])
    except RuntimeError as exc:
        raise DomainError(log.errors[0] if log.errors else f"{domain}: {exc}") from None
    return [a.symbol for a in ctl.symbolic_atoms]


@lru_cache(maxsize=32)
def _load_world(domain: Path, instance: Path | None, lexicon_file: Path, stamp: tuple[float, ...]) -> World:
    lexicon = load_lexicon(lexicon_file)
    instance = instance or lexicon.instance
    if instance is not None and not instance.is_file():
        raise DomainError(f"{instance}: no such instance")
    atoms = _ground(domain, instance)
    entities: dict[str, Entity] = {}
    types: dict[str, set[str]] = {}
    for tname, pattern in lexicon.types.items():
        for sym in atoms:
            b = match(pattern, sym)
            if b is not None and "X" in b:
                types.setdefault(b["X"], set()).add(tname)
    for const, ts in types.items():
        thing = lexicon.things.get(const) or _derived(const)
        entities[const] = Entity(const, frozenset(ts), thing)
    robot = Thing(ROBOT, ["robot"], [], ["robots"], "you")
    entities[ROBOT] = Entity(ROBOT, frozenset({ROBOT}), robot)
    fluents = frozenset(str(s.arguments[0]) for s in atoms if s.match("fluent", 1))
    actions = frozenset(str(s.arguments[0]) for s in atoms if s.match("action", 1))
    initial = frozenset(
        str(s.arguments[0]) for s in atoms if s.match("h", 2) and s.arguments[1] == clingo.Number(0)
    )
    statics = [s for s in atoms if not s.match("h", 2) and not s.match("fluent", 1) and not s.match("action", 1)]
    return World(lexicon, domain, instance, entities, statics, fluents, actions, initial).named()


def load_world(domain: str | Path, instance: str | Path | None = None, lexicon: str | Path | None = None) -> World:
    """The domain's lexicon and the things of ``instance`` (or the lexicon's default instance).

    Cached on the files' paths and modification times: a second command is parsed without
    reading or grounding anything again.

    Raises:
        DomainError: a missing or bad domain, instance or lexicon file.
    """
    domain = Path(domain)
    if not domain.is_file():
        raise DomainError(f"{domain}: no such domain")
    lex = Path(lexicon) if lexicon else lexicon_path(domain)
    inst = Path(instance) if instance else None
    files = [domain, lex, *([inst] if inst else [])]
    stamp = tuple(f.stat().st_mtime if f.is_file() else 0.0 for f in files)
    return _load_world(domain, inst, lex, stamp)


def substitute(text: str, binding: dict[str, str]) -> str:
    """Replace the upper-case variables of ``text`` that ``binding`` binds."""
    return re.sub(r"\b([A-Z][A-Za-z0-9_]*)\b", lambda m: binding.get(m.group(1), m.group(1)), text)


def check_lexicon(world: World) -> list[str]:
    """Problems of a lexicon against its domain and instance, one located line each.

    Every type must match something; every verb is tried on every combination of things of its
    argument types: its goals must be fluents of the domain, its action an action, and the
    ``h(F,t)``/``occurs(A,t)`` atoms of its ``forbid`` fluents and actions; every state's fluent
    must be a fluent; static templates and ``where`` must name static atoms of the domain; a
    ``[desire]`` verb must take one argument of its type. (The file's own form: unknown keys,
    bad templates, unknown types, is checked when it is read, by :func:`load_lexicon`.)
    """
    lex = world.lexicon
    problems: list[str] = []
    static_names = {(s.name, len(s.arguments)) for s in world.statics if s.type == clingo.SymbolType.Function}

    def combos(types: list[str]) -> list[list[str]]:
        pools = [[e.const for e in world.of_type(t)] for t in types]
        out: list[list[str]] = [[]]
        for pool in pools:
            out = [c + [x] for c in out for x in pool]
        return out

    def ground(template: str, where: str, args: list[str]) -> list[str]:
        text = fill(template, args)
        if not where:
            return [text]
        bindings = world.lookup(fill(where, args))
        return [substitute(text, b) for b in bindings]

    def check_static(template: str, key: str) -> None:
        name, targs = _pattern(template)
        if (name, len(targs)) not in static_names:
            table = ".".join(key.split(".")[:2])
            problems.append(f"{lex.where(key, template)}: {table}: {name}/{len(targs)} ({template}) is no static atom of "
                            f"{world.domain} and its instance")

    for tname, atom in lex.types.items():
        if tname not in {t for e in world.entities.values() for t in e.types}:
            problems.append(f"{lex.where(f'types.{tname}')}: types.{tname}: {atom} matches nothing in {world.domain}"
                            + (f" and {world.instance}" if world.instance else ""))
    for verb in lex.verbs.values():
        key = f"verbs.{verb.key}"
        if verb.where:
            check_static(verb.where, f"{key}.where")
        for args in combos(verb.args):
            for template in [*verb.goal, *verb.for_me]:
                for fluent in ground(template, verb.where, args):
                    if fluent not in world.fluents:
                        problems.append(f"{lex.where(key, template)}: {key}: goal {fluent} is not a fluent of {world.domain}")
            if verb.action and fill(verb.action, args) not in world.actions:
                problems.append(f"{lex.where(key + '.action')}: {key}: action {fill(verb.action, args)} is not an action of {world.domain}")
            for kind, term in (a for body in verb.forbid for a in body_atoms(fill(body, args))):
                if re.search(r"\b[A-Z]", term):
                    continue
                known = world.actions if kind == "occurs" else world.fluents
                if term not in known:
                    what = "an action" if kind == "occurs" else "a fluent"
                    problems.append(f"{lex.where(key + '.forbid')}: {key}: forbid names {term}, which is not {what} of {world.domain}")
    for kind, table in (("states", lex.states), ("relations", lex.relations)):
        for state in table.values():
            key = f"{kind}.{state.key}"
            for sense in state.senses:
                for template in sense.static:
                    check_static(template, key)
                if not sense.fluent:
                    continue
                for args in combos(sense.args):
                    if sense.where:
                        check_static(sense.where, key)
                        if any(f not in world.fluents for f in ground(sense.fluent, sense.where, args)):
                            bad = next(f for f in ground(sense.fluent, sense.where, args) if f not in world.fluents)
                            problems.append(f"{lex.where(key, sense.fluent)}: {key}: {bad} is not a fluent of {world.domain}")
                        continue
                    if fill(sense.fluent, args) not in world.fluents:
                        problems.append(f"{lex.where(key, sense.fluent)}: {key}: {fill(sense.fluent, args)} is not a fluent of {world.domain}")
    for t, key in lex.desire.items():
        verb = lex.verbs[key]
        if verb.args != [t]:
            problems.append(f"{lex.where(f'desire.{t}')}: desire.{t}: verb {key!r} takes {verb.args}, not one {t}")
    return list(dict.fromkeys(problems))


def body_atoms(body: str) -> list[tuple[str, str]]:
    """``occurs(A,t)`` and ``h(F,t)`` atoms of a rule body: ``[("occurs", "A"), ("h", "F")]``."""
    out = []
    for m in re.finditer(r"\b(occurs|h)\(", body):
        depth, i = 1, m.end()
        while i < len(body) and depth:
            depth += {"(": 1, ")": -1}.get(body[i], 0)
            i += 1
        inner = body[m.end(): i - 1]
        term, _, step = inner.rpartition(",")
        if step.strip() in ("t", "T", "t-1"):
            out.append((m.group(1), term))
    return out
