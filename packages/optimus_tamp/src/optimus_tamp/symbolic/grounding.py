"""Ground a PDDL problem into bitmask actions and derived-predicate rules.

Static predicates (those no action changes) are evaluated away while grounding, and
action parameters are enumerated by joining the static atoms of each precondition, so
``place`` with six parameters grounds only over certified ``Kin``/``Supported`` tuples
instead of the full cross product. Fluent and derived atoms become bits of a Python
``int``; a state is such an int, which makes applicability and effects single bitwise
operations. A final delete-relaxed reachability pass drops what can never happen.
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from optimus_tamp.errors import InvalidInputError
from optimus_tamp.symbolic.domain import ActionSchema, Domain
from optimus_tamp.symbolic.formulas import (
    AndF,
    Atom,
    AtomF,
    EqualsF,
    ExistsF,
    Formula,
    NotF,
    OrF,
)

COST_SCALE = 1000
"""Action costs are integers: real costs times this (so 1 mrad of joint motion is 1)."""

CostFunction = Callable[[str, tuple[str, ...]], float]


@dataclass
class Problem:
    """A grounded-object PDDL problem: objects, static and fluent initial facts, goal."""

    objects: dict[str, str]  # name -> type
    static_facts: set[Atom]
    init: set[Atom]
    goal: tuple[Atom, ...]
    cost_function: CostFunction = field(default=lambda name, args: 0.0)
    # Extra integer cost per ground action, e.g. penalties for failing stream outputs.
    action_penalty: Callable[[str, tuple[str, ...]], int] = field(default=lambda name, args: 0)


@dataclass(frozen=True)
class GroundAction:
    name: str
    arguments: tuple[str, ...]
    pre_mask: int
    neg_mask: int
    add_mask: int
    del_mask: int
    cost: int
    pre_facts: tuple[int, ...]
    add_facts: tuple[int, ...]

    def __str__(self) -> str:
        return f"({self.name} {' '.join(self.arguments)})"


@dataclass(frozen=True)
class DerivedRule:
    """``head`` holds if every fact of ``pos_mask`` holds and none of ``neg_mask``."""

    head: int
    pos_mask: int
    neg_mask: int
    pos_facts: tuple[int, ...]


@dataclass
class GroundTask:
    facts: list[Atom]
    fact_id: dict[Atom, int]
    init: int
    goal_mask: int
    actions: list[GroundAction]
    strata: list[list[DerivedRule]]
    derived_mask: int

    def closure(self, fluents: int) -> int:
        """The state: fluent bits plus every derived fact they imply (stratified)."""
        state = fluents & ~self.derived_mask
        for rules in self.strata:
            changed = True
            while changed:  # fixpoint for positive recursion inside a stratum
                changed = False
                for rule in rules:
                    bit = 1 << rule.head
                    if state & bit:
                        continue
                    if (state & rule.pos_mask) == rule.pos_mask and not state & rule.neg_mask:
                        state |= bit
                        changed = True
        return state

    def applicable(self, state: int) -> Iterator[GroundAction]:
        for action in self.actions:
            if (state & action.pre_mask) == action.pre_mask and not state & action.neg_mask:
                yield action

    def successor(self, state: int, action: GroundAction) -> int:
        return self.closure((state & ~action.del_mask) | action.add_mask)

    def is_goal(self, state: int) -> bool:
        return (state & self.goal_mask) == self.goal_mask

    def atoms(self, state: int) -> list[Atom]:
        return [fact for i, fact in enumerate(self.facts) if state >> i & 1]


# --- ground expressions (negation normal form) ------------------------------------------
@dataclass(frozen=True)
class _Lit:
    atom: Atom
    positive: bool


@dataclass(frozen=True)
class _And:
    operands: tuple[object, ...]


@dataclass(frozen=True)
class _Or:
    operands: tuple[object, ...]


_TRUE = _And(())
_FALSE = _Or(())


def _conj(operands: list[object]) -> object:
    flat: list[object] = []
    for op in operands:
        if op == _FALSE:
            return _FALSE
        if isinstance(op, _And):
            flat.extend(op.operands)
        else:
            flat.append(op)
    return flat[0] if len(flat) == 1 else _And(tuple(flat))


def _disj(operands: list[object]) -> object:
    flat: list[object] = []
    for op in operands:
        if op == _TRUE:
            return _TRUE
        if isinstance(op, _Or):
            flat.extend(op.operands)
        else:
            flat.append(op)
    return flat[0] if len(flat) == 1 else _Or(tuple(flat))


def _dnf(expression: object) -> list[list[_Lit]]:
    """Disjunctive normal form as a list of literal conjunctions."""
    if isinstance(expression, _Lit):
        return [[expression]]
    if isinstance(expression, _Or):
        return [term for op in expression.operands for term in _dnf(op)]
    if isinstance(expression, _And):
        terms: list[list[_Lit]] = [[]]
        for op in expression.operands:
            terms = [t + u for t in terms for u in _dnf(op)]
        return terms
    raise TypeError(expression)


class Grounder:
    """Grounds one :class:`Problem` against one :class:`Domain`."""

    def __init__(self, domain: Domain, problem: Problem) -> None:
        self.domain = domain
        self.problem = problem
        self.static = domain.static_predicates
        self._by_type: dict[str, list[str]] = defaultdict(list)
        for name, kind in sorted(problem.objects.items()):
            for candidate in domain.parent_type.keys() | {"object", kind}:
                if domain.is_subtype(kind, candidate):
                    self._by_type[candidate].append(name)
        self._static_by_predicate: dict[str, list[tuple[str, ...]]] = defaultdict(list)
        for atom in sorted(problem.static_facts):
            if atom[0] not in self.static:
                raise InvalidInputError(
                    f"{atom} is given as static, but {atom[0]} is changed by actions."
                )
            self._static_by_predicate[atom[0]].append(atom[1:])
        self._static_set = set(problem.static_facts)
        self._index_cache: dict[tuple[str, tuple[int, ...]], dict[tuple[str, ...], list]] = {}

    # --- static joins --------------------------------------------------------------------
    def _lookup(self, atom: AtomF, binding: dict[str, str]) -> list[tuple[str, ...]]:
        bound = tuple(i for i, t in enumerate(atom.terms) if not t.startswith("?") or t in binding)
        key = (atom.predicate, bound)
        if key not in self._index_cache:
            index: dict[tuple[str, ...], list] = defaultdict(list)
            for args in self._static_by_predicate[atom.predicate]:
                index[tuple(args[i] for i in bound)].append(args)
            self._index_cache[key] = index
        values = tuple(binding.get(atom.terms[i], atom.terms[i]) for i in bound)
        return self._index_cache[key].get(values, [])

    def _bindings(
        self,
        variables: tuple[tuple[str, str], ...],
        conjuncts: list[AtomF],
        binding: dict[str, str],
    ) -> Iterator[dict[str, str]]:
        """Extensions of ``binding`` to ``variables``, joined over static ``conjuncts``."""
        static_atoms = [a for a in conjuncts if a.predicate in self.static]

        def join(i: int, current: dict[str, str]) -> Iterator[dict[str, str]]:
            if i == len(static_atoms):
                free = [(v, t) for v, t in variables if v not in current]
                domains = [self._by_type.get(t, []) for _, t in free]
                for values in itertools.product(*domains):
                    extended = dict(current)
                    extended.update({v: value for (v, _), value in zip(free, values, strict=True)})
                    yield extended
                return
            atom = static_atoms[i]
            for args in self._lookup(atom, current):
                extended = dict(current)
                consistent = True
                for term, value in zip(atom.terms, args, strict=True):
                    if term.startswith("?") and extended.setdefault(term, value) != value:
                        consistent = False
                        break
                if consistent:
                    yield from join(i + 1, extended)

        wanted = {v for v, _ in variables}
        types = dict(variables)
        for result in join(0, dict(binding)):
            if all(result[v] in self._typed_set(types[v]) for v in wanted if v in result):
                yield result

    def _typed_set(self, kind: str) -> set[str]:
        cache = self.__dict__.setdefault("_typed_sets", {})
        if kind not in cache:
            cache[kind] = set(self._by_type.get(kind, []))
        return cache[kind]

    # --- formulas ------------------------------------------------------------------------
    def ground(self, formula: Formula, binding: dict[str, str], positive: bool = True) -> object:
        """Ground ``formula`` into negation normal form, evaluating static atoms."""
        match formula:
            case AtomF():
                atom = formula.substitute(binding)
                if formula.predicate in self.static:
                    return _TRUE if (atom in self._static_set) == positive else _FALSE
                return _Lit(atom, positive)
            case EqualsF(left, right):
                same = binding.get(left, left) == binding.get(right, right)
                return _TRUE if same == positive else _FALSE
            case NotF(operand):
                return self.ground(operand, binding, not positive)
            case AndF(operands) | OrF(operands):
                parts = [self.ground(op, binding, positive) for op in operands]
                conjunctive = isinstance(formula, AndF) == positive
                return _conj(parts) if conjunctive else _disj(parts)
            case ExistsF(variables, body):
                conjuncts = list(body.operands) if isinstance(body, AndF) else [body]
                atoms = [c for c in conjuncts if isinstance(c, AtomF)]
                parts = [
                    self.ground(body, extended, positive)
                    for extended in self._bindings(variables, atoms, binding)
                ]
                return _disj(parts) if positive else _conj(parts)
        raise TypeError(f"Not a formula: {formula!r}")

    def _schema_bindings(self, schema: ActionSchema) -> Iterator[dict[str, str]]:
        pre = schema.precondition
        conjuncts = list(pre.operands) if isinstance(pre, AndF) else [pre]
        atoms = [c for c in conjuncts if isinstance(c, AtomF)]
        yield from self._bindings(schema.parameters, atoms, {})


def ground_task(domain: Domain, problem: Problem) -> GroundTask:
    """Ground ``problem``: actions, stratified derived rules, the initial state and goal."""
    grounder = Grounder(domain, problem)
    facts: list[Atom] = []
    fact_id: dict[Atom, int] = {}

    def fid(atom: Atom) -> int:
        if atom not in fact_id:
            fact_id[atom] = len(facts)
            facts.append(atom)
        return fact_id[atom]

    def masks(term: list[_Lit]) -> tuple[int, int, tuple[int, ...]]:
        pos = neg = 0
        pos_facts = []
        for literal in term:
            bit = 1 << fid(literal.atom)
            if literal.positive:
                pos |= bit
                pos_facts.append(fid(literal.atom))
            else:
                neg |= bit
        return pos, neg, tuple(pos_facts)

    # Derived rules, stratified so negated derived atoms are computed first.
    rules_by_predicate: dict[str, list[DerivedRule]] = defaultdict(list)
    for schema in domain.derived:
        for binding in grounder._bindings(schema.parameters, [], {}):
            head = (schema.predicate, *(binding[v] for v, _ in schema.parameters))
            for term in _dnf(grounder.ground(schema.body, binding)):
                pos, neg, pos_facts = masks(term)
                rules_by_predicate[schema.predicate].append(
                    DerivedRule(fid(head), pos, neg, pos_facts)
                )
    strata = [
        [rule for p in level for rule in rules_by_predicate[p]] for level in _stratify(domain)
    ]

    actions: list[GroundAction] = []
    for schema in domain.actions:
        for binding in grounder._schema_bindings(schema):
            arguments = tuple(binding[v] for v, _ in schema.parameters)
            if schema.cost.function is not None:
                args = tuple(binding.get(a, a) for a in schema.cost.arguments)
                real_cost = problem.cost_function(schema.cost.function, args)
            else:
                real_cost = schema.cost.constant
            cost = round(real_cost * COST_SCALE) + problem.action_penalty(schema.name, arguments)
            add = [a.substitute(binding) for a in schema.add]
            delete = [a.substitute(binding) for a in schema.delete]
            for term in _dnf(grounder.ground(schema.precondition, binding)):
                pos, neg, pos_facts = masks(term)
                add_mask = _mask(fid(a) for a in add)
                del_mask = _mask(fid(a) for a in delete) & ~add_mask
                actions.append(
                    GroundAction(
                        schema.name,
                        arguments,
                        pos,
                        neg,
                        add_mask,
                        del_mask,
                        max(cost, 0),
                        pos_facts,
                        tuple(fid(a) for a in sorted(set(add))),
                    )
                )

    for atom in problem.init:
        fid(atom)
    init = _mask(fact_id[a] for a in problem.init)
    goal_mask = _mask(fid(a) for a in problem.goal)
    derived_mask = _mask(r.head for rules in strata for r in rules)
    task = GroundTask(facts, fact_id, 0, goal_mask, actions, strata, derived_mask)
    task.init = task.closure(init)
    return _prune_unreachable(task)


def _mask(fact_ids: Iterator[int] | list[int]) -> int:
    mask = 0
    for fact in fact_ids:
        mask |= 1 << fact
    return mask


def _stratify(domain: Domain) -> list[list[str]]:
    """Derived predicates in evaluation order; a negated dependency forces a later stratum."""
    derived = {d.predicate: d for d in domain.derived}
    level = dict.fromkeys(derived, 0)

    def dependencies(formula: Formula, negated: bool) -> Iterator[tuple[str, bool]]:
        match formula:
            case AtomF(predicate, _):
                yield predicate, negated
            case NotF(operand):
                yield from dependencies(operand, not negated)
            case AndF(operands) | OrF(operands):
                for op in operands:
                    yield from dependencies(op, negated)
            case ExistsF(_, body):
                yield from dependencies(body, negated)

    for _ in range(len(derived) + 1):
        changed = False
        for name, schema in derived.items():
            for dependency, negated in dependencies(schema.body, False):
                if dependency in derived:
                    needed = level[dependency] + (1 if negated else 0)
                    if needed > level[name]:
                        level[name] = needed
                        changed = True
        if not changed:
            break
    else:
        raise InvalidInputError("Derived predicates are not stratifiable (negation in a cycle).")
    depth = max(level.values(), default=-1) + 1
    return [sorted(p for p, v in level.items() if v == i) for i in range(depth)]


def _prune_unreachable(task: GroundTask) -> GroundTask:
    """Drop actions and rules whose positive preconditions are never reachable."""
    reached = task.init
    all_rules = [r for rules in task.strata for r in rules]
    changed = True
    while changed:
        changed = False
        for action in task.actions:
            if (reached & action.pre_mask) == action.pre_mask and action.add_mask & ~reached:
                reached |= action.add_mask
                changed = True
        for rule in all_rules:
            if (reached & rule.pos_mask) == rule.pos_mask and not reached >> rule.head & 1:
                reached |= 1 << rule.head
                changed = True
    task.actions = [a for a in task.actions if (reached & a.pre_mask) == a.pre_mask]
    task.strata = [
        [r for r in rules if (reached & r.pos_mask) == r.pos_mask] for rules in task.strata
    ]
    return task
