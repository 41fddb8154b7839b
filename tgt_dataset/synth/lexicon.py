"""The synthetic corpus's lexicon: imagistic concepts (each with synonyms, a part of speech and a 3D motion form
of the same name in `forms.py`) and the ordinary words the grammar fills sentences with.

Concept synonyms and ordinary words are disjoint (a test checks it), so every occurrence of a concept synonym
in the synthetic text is a concept mention and the ground truth has no hidden ambiguity.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Concept:
    name: str  # also the name of its motion form
    pos: str  # adj | noun | verb | dir  (decides how the grammar uses it)
    synonyms: tuple[str, ...]
    transitive: bool = False  # verbs: takes an object ("push the door") or not ("prices rise")


def _c(name, pos, syn, transitive=False):
    return Concept(name, pos, tuple(syn.split()), transitive)


CONCEPTS: tuple[Concept, ...] = (
    _c("big", "adj", "big huge enormous massive giant vast"),
    _c("small", "adj", "small tiny little miniature"),
    _c("high", "adj", "high tall towering"),
    _c("low", "adj", "low shallow"),
    _c("long", "adj", "long wide lengthy"),
    _c("many", "adj", "many countless numerous"),
    _c("flat", "adj", "flat level even"),
    _c("circle", "noun", "circle cycle ring loop"),
    _c("wall", "noun", "wall barrier fence"),
    _c("box", "noun", "box container package"),
    _c("ball", "noun", "ball sphere globe"),
    _c("line", "noun", "line row path"),
    _c("wave", "noun", "wave ripple tide"),
    _c("bridge", "noun", "bridge link"),
    _c("explode", "verb", "explode burst erupt"),
    _c("grow", "verb", "grow expand increase"),
    _c("shrink", "verb", "shrink decrease contract"),
    _c("rise", "verb", "rise climb soar"),
    _c("fall", "verb", "fall drop collapse"),
    _c("spin", "verb", "spin rotate turn"),
    _c("separate", "verb", "separate divide split", transitive=True),
    _c("connect", "verb", "connect join combine", transitive=True),
    _c("push", "verb", "push shove press", transitive=True),
    _c("pull", "verb", "pull drag draw", transitive=True),
    _c("cut", "verb", "cut slice chop", transitive=True),
    _c("open", "verb", "open unfold unlock", transitive=True),
    _c("close", "verb", "close shut seal", transitive=True),
    _c("hold", "verb", "hold grab grasp", transitive=True),
    _c("give", "verb", "give offer hand", transitive=True),
    _c("up", "dir", "up upward upwards"),
    _c("down", "dir", "down downward downwards"),
    _c("left", "dir", "left"),
    _c("right", "dir", "right"),
    _c("forward", "dir", "forward ahead onward"),
    _c("back", "dir", "back backward behind"),
    _c("around", "dir", "around everywhere"),
    _c("together", "dir", "together"),
    _c("apart", "dir", "apart"),
    _c("self", "noun", "myself heart"),
)
CONCEPT_BY_NAME = {c.name: c for c in CONCEPTS}
SYNONYM_TO_CONCEPT = {s: c.name for c in CONCEPTS for s in c.synonyms}


def _w(s: str) -> tuple[str, ...]:
    return tuple(s.split())


# Ordinary (non-concept) words by slot. Multi-word entries use "_" and are split by the grammar.
OPENERS = _w("So, And Now, Well, Actually, Look, Today Honestly, Basically, Still, Then Okay, Yes, Of_course, "
             "In_fact, You_know, I_mean, The_thing_is, Here's_the_thing:")
SUBJECTS_PL = _w("we they people scientists engineers children teachers families companies researchers "
                 "doctors farmers kids students parents cities governments")
SUBJECTS_SG = _w("she he it everyone nobody somebody my_mother my_father our_team this_idea the_data "
                 "the_system my_friend the_market the_city")
DETERMINERS = _w("a the this that every one our my your")
NOUNS = _w("idea problem story question world future system brain city village school hospital project "
           "company market number price budget door window road river mountain garden machine computer "
           "network signal message island building planet ocean forest energy water money time decision "
           "design pattern picture experiment answer reason moment community family country engine")
NOUNS_PL = _w("ideas problems stories questions systems cities villages schools projects companies markets "
              "numbers prices doors windows roads rivers machines computers signals messages buildings "
              "planets forests decisions designs patterns pictures experiments answers reasons moments "
              "communities families countries engines")
ADJECTIVES = _w("important simple different new real amazing strange beautiful difficult interesting "
                "powerful complex basic clear natural human global local ancient modern quiet strong "
                "fragile honest useful surprising personal digital social")
VERBS_TR = _w("see make find build change learn need want share understand imagine design measure study "
              "remember follow test protect create explain solve discover choose")
VERBS_IN = _w("work matter happen change begin continue improve fail succeed learn listen wait move")
ADVERBS = _w("really actually just simply probably certainly quickly slowly finally suddenly often "
             "never always sometimes")
AUX = _w("can will could should might must")
TAILS = _w("every_day in_the_world for_years in_my_lab at_that_time in_this_country "
           "every_single_year with_our_hands by_ourselves in_the_end at_school for_a_while "
           "on_the_ground in_the_morning")
MOTION_VERBS = _w("go goes went move moves look looks step steps lean turned moved")
FILLER_SENTENCES = (
    "You know what I mean?", "Let me tell you a story.", "Thank you.", "Think about that.",
    "That's the point.", "I was there.", "It was a Tuesday.", "Bear with me.", "This is the question.",
    "And that was it.", "Nobody knew.", "I'll tell you why.", "That's what we did.", "Here's why.",
    "We tried everything.", "It made sense.", "I remember that day.", "Stay with me.",
)


def ordinary_words() -> set[str]:
    """Every lower-cased token the grammar can emit outside concept synonyms (for the disjointness check)."""
    out: set[str] = set()
    for group in (OPENERS, SUBJECTS_PL, SUBJECTS_SG, DETERMINERS, NOUNS, NOUNS_PL, ADJECTIVES, VERBS_TR, VERBS_IN,
                  ADVERBS, AUX, TAILS, MOTION_VERBS):
        for entry in group:
            out.update(t.strip(",.:?!").lower() for t in entry.replace("_", " ").split())
    for s in FILLER_SENTENCES:
        out.update(t.strip(",.:?!").lower() for t in s.split())
    return out
