"""The task as a unified-planning Problem, built with UP's API instead of UP's PDDL reader.

The fluents and actions come from the encoding's domain text, the task-independent reference
(domains/), read by a small reader of the PDDL subset pickplan renders (typed predicates, actions
whose preconditions are conjunctions of literals, (= ...), and (not (exists ...)); effects,
conjunctions of literals): UP's reader needs seconds for a domain and minutes for a 3D problem.
The objects, the initial state and the goal are built from the task, fact for fact as the
problem template lists them (tests/test_up_build.py compares both ways on every encoding but
"published", whose Problem is still read from its text).
"""

from __future__ import annotations

import functools
import re
from collections.abc import Iterator

from pickplan.encodings.pddl import _problem_context

UP_BUILT = ("joint", "factored", "substep")  # encodings whose Problem is built here

_TOKEN = re.compile(r"[()]|[^\s()]+")
_FACT = re.compile(r"\(([^()]*)\)")


def _sexp(text: str) -> list:
    """The nested lists of a PDDL text (comments dropped, words lower case)."""
    stack: list[list] = [[]]
    for token in _TOKEN.findall(re.sub(r";[^\n]*", "", text).lower()):
        if token == "(":
            stack.append([])
        elif token == ")":
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(token)
    return stack[0][0]


def _typed(words: list[str]) -> Iterator[tuple[str, str]]:
    """(name, type) of a typed list `?a ?b - arm ?w - waypoint`."""
    pending: list[str] = []
    it = iter(words)
    for word in it:
        if word == "-":
            kind = next(it)
            yield from ((name, kind) for name in pending)
            pending = []
        else:
            pending.append(word)
    yield from ((name, "object") for name in pending)


@functools.cache
def _domain(text: str):
    """The domain as a Problem without objects (copied for each task), its types and fluents by name."""
    from collections import OrderedDict

    from unified_planning.model import Fluent, InstantaneousAction, Parameter, Problem
    from unified_planning.shortcuts import And, BoolType, UserType

    define = _sexp(text)
    sections = [s for s in define[2:] if isinstance(s, list)]
    types = {name: UserType(name) for s in sections if s[0] == ":types" for name, _ in _typed(s[1:])}
    problem = Problem(define[1][1])
    fluents = {}
    for name, *params in next(s[1:] for s in sections if s[0] == ":predicates"):
        signature = [Parameter(p.lstrip("?"), types[t]) for p, t in _typed(params)]
        fluents[name] = Fluent(name, BoolType(), signature)
        problem.add_fluent(fluents[name], default_initial_value=False)
    for section in (s for s in sections if s[0] == ":action"):
        fields = dict(zip(section[2::2], section[3::2]))
        params = OrderedDict((p.lstrip("?"), types[t]) for p, t in _typed(fields[":parameters"]))
        action = InstantaneousAction(section[1], params)
        scope = {f"?{p}": action.parameter(p) for p in params}
        action.add_precondition(
            And(*(_condition(c, scope, fluents, types) for c in _conjuncts(fields[":precondition"])))
        )
        for effect in _conjuncts(fields[":effect"]):
            negated = effect[0] == "not"
            atom = effect[1] if negated else effect
            action.add_effect(fluents[atom[0]](*(scope[a] for a in atom[1:])), not negated)
        problem.add_action(action)
    return problem, types, fluents


def _conjuncts(expression: list) -> list:
    return expression[1:] if expression and expression[0] == "and" else [expression]


def _condition(expression: list, scope: dict, fluents: dict, types: dict):
    from unified_planning.model import Variable
    from unified_planning.shortcuts import And, Equals, Exists, Not

    head = expression[0]
    if head == "not":
        return Not(_condition(expression[1], scope, fluents, types))
    if head == "and":
        return And(*(_condition(e, scope, fluents, types) for e in expression[1:]))
    if head == "=":
        return Equals(scope[expression[1]], scope[expression[2]])
    if head == "exists":
        variables = [Variable(v.lstrip("?"), types[t]) for v, t in _typed(expression[1])]
        inner = scope | {f"?{v.name}": v for v in variables}
        return Exists(_condition(expression[2], inner, fluents, types), *variables)
    return fluents[head](*(scope[a] for a in expression[1:]))


def build_up_problem(task, encoding: str, domain_text: str):
    """The task's UP Problem in a two-arm or substep encoding (UP_BUILT)."""
    from unified_planning.model import Object
    from unified_planning.shortcuts import And

    base, types, fluents = _domain(domain_text)
    problem = base.clone()
    problem.name = "pickplan-task"
    context = _problem_context(task, encoding)
    objects = {}
    named = [
        ("arm", context["arms"]),
        ("part", context["parts"]),
        ("waypoint", [w["name"] for w in context["waypoints"]]),
    ]
    if encoding == "substep":
        named.append(("substep", context["substeps"]))
    for kind, names in named:
        for name in names:
            objects[name] = Object(name, types[kind])
    problem.add_objects(objects.values())

    manager = problem.environment.expression_manager
    nodes = {name: manager.ObjectExp(o) for name, o in objects.items()}  # made once: most facts share them
    true = manager.TRUE()

    def atom(words: str):
        name, *args = words.split()
        return manager.FluentExp(fluents[name], [nodes[a] for a in args])

    for words in _FACT.findall(" ".join(_init_facts(encoding, context))):
        problem.set_initial_value(atom(words), true)
    problem.add_goal(And(*(atom(words) for words in _FACT.findall(" ".join(_goal_facts(encoding, context))))))
    return problem


def _init_facts(encoding: str, c: dict) -> list[str]:
    """The problem template's :init (joint/problem.pddl.j2, substep/problem.pddl.j2,
    common/facts.pddl.j2), as fact strings."""
    if encoding == "substep":
        facts = [f"(current {c['substeps'][0]})", *c["cycle"]]
    else:
        facts = ["(first-turn)", f"(first {c['arms'][0]})", f"(second {c['arms'][1]})"]
    facts += [a["facts"] for a in c["arm_starts"]] + [p["facts"] for p in c["part_facts"]]
    facts += [f"(vacant {w})" for w in c["vacant"]] + c["neighbours"]
    for a in c["reach"]:
        facts += a["reachable"] + a["grip"]
    for pair in c["pairs"]:
        facts += pair.get("free", []) + pair.get("collide", []) + pair.get("swap_ends", [])
    if c["hands_over"]:
        facts += c["hands_over"] + c["receivers"] + [f for r in c["relays"] for f in r["facts"]] + c["relay_vacant"]
    if encoding != "substep":
        facts += [f for g in c["swap_guards"] for f in (g["move"], *g["escapes"])]
    return facts


def _goal_facts(encoding: str, c: dict) -> list[str]:
    turn = f"(current {c['substeps'][0]})" if encoding == "substep" else "(first-turn)"
    return [
        turn,
        *(f"(delivered {p})" for p in c["goal_parts"]),
        *(f"(empty {a})" for a in c["arms"]),
        *c["goal_parks"],
    ]
