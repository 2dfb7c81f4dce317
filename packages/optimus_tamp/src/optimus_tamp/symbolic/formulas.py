"""A small first-order formula language, converted from the ``pddl`` package's AST.

Only what the grounder needs: atoms over variables and constants, negation, conjunction,
disjunction and existential quantification over typed variables.
"""

from __future__ import annotations

from dataclasses import dataclass

Atom = tuple[str, ...]
"""A ground atom: predicate name followed by object names, e.g. ``("AtPose", "cube_0", "p0")``."""


@dataclass(frozen=True)
class AtomF:
    predicate: str
    terms: tuple[str, ...]  # variables start with "?", anything else is a constant

    def substitute(self, binding: dict[str, str]) -> Atom:
        return (self.predicate, *(binding.get(t, t) for t in self.terms))


@dataclass(frozen=True)
class NotF:
    operand: Formula


@dataclass(frozen=True)
class AndF:
    operands: tuple[Formula, ...]


@dataclass(frozen=True)
class OrF:
    operands: tuple[Formula, ...]


@dataclass(frozen=True)
class ExistsF:
    variables: tuple[tuple[str, str], ...]  # (name, type)
    body: Formula


@dataclass(frozen=True)
class EqualsF:
    left: str
    right: str


Formula = AtomF | NotF | AndF | OrF | ExistsF | EqualsF


def free_atoms(formula: Formula) -> list[AtomF]:
    """Every atom occurring in ``formula`` (under any connective)."""
    match formula:
        case AtomF():
            return [formula]
        case NotF(operand):
            return free_atoms(operand)
        case AndF(operands) | OrF(operands):
            return [a for op in operands for a in free_atoms(op)]
        case ExistsF(_, body):
            return free_atoms(body)
        case EqualsF():
            return []
    raise TypeError(f"Not a formula: {formula!r}")
