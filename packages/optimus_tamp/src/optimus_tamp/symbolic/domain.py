"""Load a PDDL domain with the ``pddl`` package and turn it into plain schemas.

The ``pddl`` package (MIT) parses and validates the file, including derived predicates,
negative preconditions and action costs; we then convert its AST into the small
dataclasses below, which the grounder understands.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import pddl
from pddl.logic import base as pddl_base
from pddl.logic import functions as pddl_functions
from pddl.logic.predicates import DerivedPredicate, EqualTo, Predicate

from optimus_tamp.errors import InvalidInputError
from optimus_tamp.symbolic.formulas import AndF, AtomF, EqualsF, ExistsF, Formula, NotF, OrF

DEFAULT_DOMAIN = "domain.pddl"


@dataclass(frozen=True)
class CostTerm:
    """An action's cost: a constant, or a numeric function of its parameters."""

    constant: float = 0.0
    function: str | None = None
    arguments: tuple[str, ...] = ()


@dataclass(frozen=True)
class ActionSchema:
    name: str
    parameters: tuple[tuple[str, str], ...]  # (variable, type)
    precondition: Formula
    add: tuple[AtomF, ...]
    delete: tuple[AtomF, ...]
    cost: CostTerm


@dataclass(frozen=True)
class DerivedSchema:
    predicate: str
    parameters: tuple[tuple[str, str], ...]
    body: Formula


@dataclass(frozen=True)
class Domain:
    name: str
    parent_type: dict[str, str | None]
    predicates: dict[str, tuple[str, ...]]  # predicate -> parameter types
    actions: tuple[ActionSchema, ...]
    derived: tuple[DerivedSchema, ...]

    @property
    def fluent_predicates(self) -> frozenset[str]:
        """Predicates some action adds or deletes."""
        return frozenset(a.predicate for s in self.actions for a in (*s.add, *s.delete))

    @property
    def derived_predicates(self) -> frozenset[str]:
        return frozenset(d.predicate for d in self.derived)

    @property
    def static_predicates(self) -> frozenset[str]:
        return frozenset(self.predicates) - self.fluent_predicates - self.derived_predicates

    def is_subtype(self, child: str, ancestor: str) -> bool:
        current: str | None = child
        while current is not None:
            if current == ancestor:
                return True
            current = self.parent_type.get(current)
        return ancestor == "object"

    def action(self, name: str) -> ActionSchema:
        for schema in self.actions:
            if schema.name == name:
                return schema
        raise KeyError(f"Domain {self.name} has no action {name!r}.")


def _term_name(term: object) -> str:
    name = str(getattr(term, "name", term))
    return f"?{name}" if type(term).__name__ == "Variable" else name


def _typed(variables: object) -> tuple[tuple[str, str], ...]:
    typed = []
    for variable in variables:  # type: ignore[attr-defined]
        tags = sorted(variable.type_tags) or ["object"]
        if len(tags) > 1:
            raise InvalidInputError(f"Variable ?{variable.name} has several types {tags}; use one.")
        typed.append((f"?{variable.name}", str(tags[0])))
    return tuple(typed)


def _formula(node: object) -> Formula:
    match node:
        case Predicate():
            return AtomF(str(node.name), tuple(_term_name(t) for t in node.terms))
        case EqualTo():
            return EqualsF(_term_name(node.left), _term_name(node.right))
        case pddl_base.Not():
            return NotF(_formula(node.argument))
        case pddl_base.And():
            return AndF(tuple(_formula(op) for op in node.operands))
        case pddl_base.Or():
            return OrF(tuple(_formula(op) for op in node.operands))
        case pddl_base.ExistsCondition():
            return ExistsF(_typed(node.variables), _formula(node.condition))
    raise InvalidInputError(f"Unsupported PDDL condition {node!r} ({type(node).__name__}).")


def _effects(node: object) -> tuple[list[AtomF], list[AtomF], CostTerm]:
    add: list[AtomF] = []
    delete: list[AtomF] = []
    cost = CostTerm()
    operands = node.operands if isinstance(node, pddl_base.And) else [node]
    for effect in operands:
        match effect:
            case Predicate():
                add.append(_formula(effect))  # type: ignore[arg-type]
            case pddl_base.Not(argument=Predicate() as atom):
                delete.append(_formula(atom))  # type: ignore[arg-type]
            case pddl_functions.Increase():
                target, amount = effect.operands
                if str(getattr(target, "name", "")) != "total-cost":
                    raise InvalidInputError(
                        f"Only (increase (total-cost) ...) is supported: {effect}"
                    )
                if isinstance(amount, pddl_functions.NumericFunction):
                    cost = CostTerm(
                        function=str(amount.name),
                        arguments=tuple(_term_name(t) for t in amount.terms),
                    )
                else:
                    cost = CostTerm(constant=float(str(amount)))
            case _:
                raise InvalidInputError(
                    f"Unsupported effect {effect!r}; use atoms, negations, costs."
                )
    return add, delete, cost


def load_domain(path: Path | None = None) -> Domain:
    """Parse ``path`` (default: the packaged pick-and-place domain) into a :class:`Domain`."""
    if path is None:
        path = Path(str(resources.files("optimus_tamp.pddl") / DEFAULT_DOMAIN))
    parsed = pddl.parse_domain(str(path))
    predicates = {
        str(p.name): tuple(sorted(t.type_tags)[0] if t.type_tags else "object" for t in p.terms)
        for p in parsed.predicates
    }
    actions = []
    for action in parsed.actions:
        add, delete, cost = _effects(action.effect)
        actions.append(
            ActionSchema(
                name=str(action.name),
                parameters=_typed(action.parameters),
                precondition=_formula(action.precondition),
                add=tuple(add),
                delete=tuple(delete),
                cost=cost,
            )
        )
    derived = []
    for rule in parsed.derived_predicates:
        assert isinstance(rule, DerivedPredicate)
        derived.append(
            DerivedSchema(
                predicate=str(rule.predicate.name),
                parameters=_typed(rule.predicate.terms),
                body=_formula(rule.condition),
            )
        )
    parent_type = {str(k): (str(v) if v is not None else None) for k, v in parsed.types.items()}
    return Domain(
        name=str(parsed.name),
        parent_type=parent_type,
        predicates=predicates,
        actions=tuple(sorted(actions, key=lambda a: a.name)),
        derived=tuple(sorted(derived, key=lambda d: d.predicate)),
    )
