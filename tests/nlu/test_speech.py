"""Speech: commands synthesised with espeak-ng, recognised offline by pocketsphinx, then parsed.

The WAV files are made at test time: espeak-ng speaks each command (en-us voice, 140 words a
minute) at its own 22.05 kHz, and the test resamples it to 16 kHz mono 16-bit with
:func:`kejia_bt.nlu.speech.resample` (band-limited, numpy only: no sox needed). A command
passes when the recognised words mean exactly what the typed command means (same ASP); the
recogniser may hear "that" for "the", which means the same.

The recogniser's grammar tests need no espeak-ng: they check that the JSGF grammar is made from
the parser's grammar and that its automaton accepts the parser's sentences.
"""

from __future__ import annotations

import shutil
import subprocess
import wave

import numpy as np
import pytest

from kejia_bt.nlu import AmbiguousReferenceError, language, parse_command
from kejia_bt.nlu.errors import NoReferentError
from kejia_bt.nlu.speech import SpeechError, compile_jsgf, jsgf, jsgf_report, read_wav, recognise, resample, understand

from .conftest import WORLDS

ESPEAK = shutil.which("espeak-ng")
needs_espeak = pytest.mark.skipif(
    ESPEAK is None, reason="espeak-ng is not installed (scripts/system.d/20-speech.sh installs it)"
)

SPOKEN = [
    ("kitchen", "heat the popcorn but don't put the cup on the counter"),
    ("kitchen", "open the oven and then put the cup in it"),
    ("kitchen", "never open the oven"),
    ("kitchen", "keep the oven door closed"),
    ("kitchen", "the cup is on the table"),
    ("kitchen", "grab the box and the pen"),
    ("kitchen", "close the oven"),
    ("household", "grasp the coffee from the dining table for me"),
    ("household", "don't enter the bedroom"),
    ("household", "bring me the coffee"),
    ("household", "the milk is in the fridge"),
    ("household", "put the book on the shelf"),
    ("household", "never open the fridge"),
    ("household", "bring me the milk and the coffee"),
    ("household", "open the fridge"),
]


def synthesise(text: str, path) -> None:
    """``text`` spoken by espeak-ng into a 16 kHz mono 16-bit WAV file."""
    raw = path.with_suffix(".22k.wav")
    subprocess.run([ESPEAK, "-v", "en-us", "-s", "140", "-w", str(raw), text], check=True, capture_output=True)
    with wave.open(str(raw), "rb") as w:
        rate = w.getframerate()
        samples = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").astype(np.float64)
    out = np.clip(np.round(resample(samples, rate, 16000)), -32768, 32767).astype("<i2")
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(16000)
        w.writeframes(out.tobytes())


@needs_espeak
@pytest.mark.slow
@pytest.mark.parametrize(("world", "text"), SPOKEN, ids=[t for _, t in SPOKEN])
def test_spoken_command_means_what_it_says(world, text, tmp_path):
    wav = tmp_path / "command.wav"
    synthesise(text, wav)
    with wave.open(str(wav), "rb") as w:
        assert (w.getframerate(), w.getnchannels(), w.getsampwidth()) == (16000, 1, 2)
    heard = recognise(wav, *WORLDS[world])
    want = [i.asp for i in parse_command(text, *WORLDS[world]).items]
    assert [i.asp for i in parse_command(heard, *WORLDS[world]).items] == want, heard


@needs_espeak
@pytest.mark.slow
def test_understand_is_recognise_then_parse(tmp_path):
    wav = tmp_path / "bring.wav"
    synthesise("bring me the coffee", wav)
    command = understand(wav, *WORLDS["household"])
    assert command.goals == ["delivered(coffee)"] and command.sentence == recognise(wav, *WORLDS["household"])


def test_the_recognisers_grammar_is_the_parsers():
    from .test_sentences import SENTENCES

    text = jsgf(language(*WORLDS["kitchen"]))
    assert text.startswith("#JSGF V1.0;\ngrammar kejia;\npublic <command> = <r0>;")
    for name in ("kitchen", "household"):
        lang = language(*WORLDS[name])
        automaton = compile_jsgf(jsgf(lang))
        said = [s for w, s, _ in SENTENCES if w == name and not any(c in s for c in ",.")]
        assert len(said) > 20
        for sentence in said:
            assert automaton.accepts(sentence.lower().split()), sentence
        for nonsense in ["the the cup", "put the cup", "heat", "bring me the"]:
            assert not automaton.accepts(nonsense.split())


def test_words_without_pronunciation_are_reported():
    missing = jsgf_report(language(*WORLDS["kitchen"]))
    assert "worktop" in missing and "kejia" in missing and "popcorn" not in missing


def test_jsgf_compiler_on_a_small_grammar():
    grammar = """#JSGF V1.0;
grammar t;
public <cmd> = <clause> | <clause> and <cmd>;
<clause> = [ please ] ( open | close ) <np>;
<np> = the <noun> | the <noun> of <np>;
<noun> = door | oven;
"""
    auto = compile_jsgf(grammar)
    assert auto.accepts("please open the door and close the oven".split())
    assert auto.accepts("open the door of the oven of the door".split())
    assert not auto.accepts("open the".split()) and not auto.accepts("please please open the door".split())
    assert auto.size <= 8  # minimal: the states of "[please] (open|close) the noun (of the noun)* (and ...)*"


def test_unreadable_recordings(tmp_path):
    bad = tmp_path / "bad.wav"
    bad.write_bytes(b"not a wav")
    with pytest.raises(SpeechError, match="not a readable WAV file"):
        read_wav(bad)
    with pytest.raises(SpeechError, match="not a readable WAV file"):
        recognise(tmp_path / "missing.wav", *WORLDS["kitchen"])


def test_other_rates_are_resampled(tmp_path):
    path = tmp_path / "tone.wav"
    rate = 22050
    tone = (8000 * np.sin(2 * np.pi * 440 * np.arange(rate) / rate)).astype("<i2")
    with wave.open(str(path), "wb") as w:
        w.setnchannels(2)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(np.repeat(tone, 2).tobytes())
    samples = read_wav(path)
    assert len(samples) == 16000
    spectrum = np.abs(np.fft.rfft(samples.astype(float)))
    assert abs(int(np.argmax(spectrum)) - 440) <= 1  # one second at 16 kHz: bin = Hz


def test_the_recognisers_grammar_is_weighted_by_the_lexicons_plain_commands():
    from kejia_bt.nlu.speech import _fsg_of, arc_counts, canonical_commands

    lang = language(*WORLDS["kitchen"])
    commands = canonical_commands(lang)
    assert ["heat", "the", "popcorn"] in commands and ["the", "oven", "is", "open"] in commands
    automaton = compile_jsgf(jsgf(lang))
    counts = arc_counts(automaton, commands)
    assert sum(automaton.accepts(c) for c in commands) > 0.8 * len(commands) and counts
    start, final, transitions = _fsg_of(lang)
    out: dict[int, float] = {}
    for q, _, p, _ in transitions:
        out[q] = out.get(q, 0.0) + p
    assert all(abs(total - 1.0) < 1e-6 for total in out.values())
    # after a verb, "the" is likelier than "that" (each plain command says "the")
    heat = next(d for q, d, _, w in transitions if q == start and w == "heat" and d != final)
    after = {w: p for q, _, p, w in transitions if q == heat}
    assert after["the"] > 10 * after["that"]


def test_the_typed_only_forms_and_attributes_are_not_in_the_recognisers_grammar():
    automaton = compile_jsgf(jsgf(language(*WORLDS["kitchen"])))
    assert automaton.accepts("put the cup in the oven".split())
    for typed in ["put the cup inside", "never open the oven while you are holding the cup", "put the blue cup in the oven"]:
        assert not automaton.accepts(typed.split()), typed


def test_the_second_pass_grammar_is_typed_by_the_verbs_arguments():
    """What the first pass's untyped grammar hears ("press the mug") the typed grammar cannot
    hear; its sentences are plain commands the parser understands."""
    import random

    from kejia_bt.nlu.speech import _typed_fsg_of, typed_jsgf

    for world, fine, untyped in [
        ("kitchen", ["press the button", "please pick up the bottle and then put the pen on the table",
                     "heat the popcorn but don't put the cup on the counter",
                     "never open the oven", "the oven door is open"], ["press the mug", "open the table", "heat the cup"]),
        ("household", ["go to the kitchen", "fetch the milk for me", "could you open the fridge"],
         ["open the kitchen", "put the milk on the coffee"]),
    ]:
        lang = language(*WORLDS[world])
        typed = compile_jsgf(typed_jsgf(lang))
        first = compile_jsgf(jsgf(lang))
        for s in fine:
            assert typed.accepts(s.split()), s
            parse_command(s, *WORLDS[world])
        for s in untyped:
            assert first.accepts(s.split()) and not typed.accepts(s.split()), s
        start, final, transitions = _typed_fsg_of(lang)
        out: dict[int, float] = {}
        for q, _, p, _ in transitions:
            out[q] = out.get(q, 0.0) + p
        assert all(abs(total - 1.0) < 1e-6 for total in out.values())
        # a sample of its sentences (seeded random walks through the automaton) all parse
        sample = _walks(typed, random.Random(0), 12)
        assert len({" ".join(w) for w in sample}) >= 6
        for words in sample:
            try:
                parse_command(" ".join(words), *WORLDS[world])
            except AmbiguousReferenceError:
                pass  # "the drink" with two drinks: the robot asks which one
            except NoReferentError:
                # "press the button and open it": "it" is no thing open takes; "the drink from the
                # sitting room": there is none (the typed grammar knows types, not where things are)
                assert "it" in words or "from" in words


def _walks(automaton, rng, n):
    out = []
    while len(out) < n:
        q, words = automaton.start, []
        while True:
            arcs = sorted((w, d) for w, ds in automaton.arcs[q].items() if w is not None for d in ds)
            if q in automaton.finals and (not arcs or rng.random() < 0.3):
                out.append(words)
                break
            w, q = rng.choice(arcs)
            words.append(w)
    return out


def test_the_second_pass_grammar_has_the_lexicons_other_plain_forms():
    """Made from the lexicon's types, not from sentences: "keep" a thing in a state, "stay out of"
    a room the robot can be in, two things named, "it" after "and", a dative, "I would like"."""
    from kejia_bt.nlu.speech import typed_jsgf

    for world, said, not_said in [
        ("kitchen", ["keep the oven door closed", "grab the box and the pen", "the popcorn should be cooked",
                     "pick up the box and put it on the counter", "open the oven and then put the cup in it"],
         ["put it on the counter", "keep the cup closed", "press the button and the pen"]),
        ("household", ["stay out of the bedroom", "bring me the milk and the coffee", "i would like a coffee",
                       "grasp the coffee from the dining table for me",
                       "open the fridge and take the milk out of it", "never enter the kitchen"],
         ["stay out of the sofa", "bring me the sofa"]),
    ]:
        typed = compile_jsgf(typed_jsgf(language(*WORLDS[world])))
        assert typed.minimise().size < 1000  # the decoder searches it in a tenth of a second
        for s in said:
            assert typed.accepts(s.split()), s
            parse_command(s, *WORLDS[world])
        for s in not_said:
            assert not typed.accepts(s.split()), s


def test_what_the_second_pass_heard_is_taken_only_if_the_votes_agree():
    """The same samples a little faster and slower ("votes"): if any of them is heard as another
    command, what the typed grammar heard is not taken (f3 voice: "never open the oven" heard
    "can you open the oven", and at 4 % faster "never open the oven")."""
    from kejia_bt.nlu.speech import Recognition, _negations

    heard = Recognition("enter open oven", -1.0, False, "can you open the oven", -2.0, True,
                        votes=["can you open the oven", "never open the oven"], votes_agree=False)
    assert heard.text == "enter open oven" and not heard.unsure
    agreed = Recognition("press the mug", -1.0, False, "press the button", -2.0, True,
                         votes=["press the button", "please press the button"], votes_agree=True)
    assert agreed.text == "press the button" and agreed.unsure
    # "stay out of" is a negation: not given up for a plain command
    assert _negations("stay out of the bedroom") == 1 and _negations("go to the bedroom") == 0
    assert Recognition("do not open bedroom", -1.0, False, "go in the bedroom", -2.0, True).text == "do not open bedroom"
    assert Recognition("do not open bedroom", -1.0, False, "stay out of the bedroom", -2.0, True).text == "stay out of the bedroom"


def test_a_first_pass_the_checks_doubt_is_decided_by_the_second():
    """4 % faster the first pass heard another command: the typed pass (with its votes) decides,
    and without it nothing is taken (a refusal naming both, not the first pass's guess)."""
    from kejia_bt.nlu.speech import Recognition, SpeechError, heard

    doubted = dict(first="could you lift popcorn for me", first_score=-1.0, first_means=True,
                   checks=["could you make popcorn for me"], first_doubted=True)
    sure = Recognition(**doubted, typed="could you make the popcorn for me", typed_score=-2.0, typed_means=True,
                       votes=["could you make the popcorn for me"])
    assert sure.text == "could you make the popcorn for me" and sure.unsure
    for typed in [dict(), dict(typed="can you lift the popcorn", typed_means=True, votes_agree=False)]:
        unsure = Recognition(**doubted, **typed)
        assert unsure.text == ""
        with pytest.raises(SpeechError, match='not sure what I heard \\("could you lift popcorn for me", or "could you make'):
            heard(unsure, "said.wav", "kitchen.lp")
    assert Recognition("could you lift popcorn for me", -1.0, True, checks=["could you lift popcorn"]).text.startswith("could you lift")


def test_perturbed_samples_are_longer_or_shorter_by_the_factor():
    from kejia_bt.nlu.speech import perturbed

    tone = (8000 * np.sin(2 * np.pi * 440 * np.arange(16000) / 16000)).astype("<i2")
    slower = perturbed(tone, 1.04)
    assert len(slower) == 16640 and slower.dtype == np.dtype("<i2")
    spectrum = np.abs(np.fft.rfft(slower.astype(float)))
    assert abs(int(np.argmax(spectrum)) * 16000 / len(slower) - 440 / 1.04) < 2  # lower by the factor


@needs_espeak
@pytest.mark.slow
def test_the_same_file_gives_the_same_words_after_other_files(tmp_path):
    """The decoders are made once and reused: nothing of an earlier utterance is carried over."""
    from kejia_bt.nlu.speech import recognition

    a, b = tmp_path / "a.wav", tmp_path / "b.wav"
    synthesise("press the button", a)
    synthesise("put the pen on the counter", b)
    first = recognition(a, *WORLDS["kitchen"])
    recognition(b, *WORLDS["kitchen"])
    again = recognition(a, *WORLDS["kitchen"])
    assert (first.first, first.checks, first.typed, first.votes, first.first_score) == (
        again.first, again.checks, again.typed, again.votes, again.first_score)


def test_the_second_pass_is_taken_only_when_the_first_means_nothing():
    from kejia_bt.nlu.speech import Recognition

    assert Recognition("press the button", -1.0, True, "press the button", -2.0, True).text == "press the button"
    assert Recognition("press the mug", -1.0, False, "press the button", -2.0, True).text == "press the button"
    assert Recognition("press the mug", -1.0, False, "", None, False).text == "press the mug"
    assert Recognition("heat the cup", -1.0, False, "heat the popcorn", -2.0, False).text == "heat the cup"
    # a negation the first pass heard is not given up for a plain command
    assert Recognition("heat the popcorn but don't cook that cup on that counter", -1.0, False,
                       "heat the popcorn and put the cup on the counter", -2.0, True).text.endswith("that counter")
    assert Recognition("don't cook the mug", -1.0, False, "never grab the cup", -2.0, True).text == "never grab the cup"
