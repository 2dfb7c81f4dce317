"""Procedural household-object meshes, one generator per category.

Every ``make_<category>(rng)`` draws its dimensions from ``rng`` within real-world ranges and
returns a watertight :class:`trimesh.Trimesh` in metres, in the object frame of
:class:`~optimus_envs.objects.asset.ObjectAsset` (upright, bounding box centred in x and y,
lowest point at z = 0).

The shapes are built with manifold3d's constructive solid geometry, whose booleans always return
a closed 2-manifold. That guarantee is why we use it: a mesh with holes or slivers gives the
convex decomposition and MuJoCo's inertia computation garbage. The design rules, all of them
for the Franka Panda (gripper opening 8 cm) and for stable contact simulation, are:

* every object offers at least one grasp no wider than about 7.5 cm: a diameter, a side, a
  rim wall (one finger inside the cavity), or a handle bar;
* heights stay between about 2 and 22 cm (flat magnets, 1-1.5 cm, are the one exception);
* walls and handle bars are at least 4 mm thick, because thinner shells tunnel and jitter;
* round things use :data:`SEGMENTS` facets, which keeps each mesh to a few thousand
  triangles.

Conventions inside this module: the revolve axis is z, a handle sticks out along +x (spouts
along -x), and a thin side of a box lies along y.
"""

from __future__ import annotations

from collections.abc import Sequence

import manifold3d
import numpy as np
import trimesh

from optimus_envs.errors import InvalidInputError

Manifold = manifold3d.Manifold
CrossSection = manifold3d.CrossSection

SEGMENTS = 40  # facets around a full circle: smooth enough to roll, cheap enough to simulate
HANDLE_SEGMENTS = 16  # facets around a handle bar's cross-section
_BIG = 1.0  # metres; larger than any object, for clipping half-planes and open tops


# ---------------------------------------------------------------------------------------------
# Conversion and framing
# ---------------------------------------------------------------------------------------------


def to_trimesh(solid: Manifold) -> trimesh.Trimesh:
    """Convert a manifold3d solid to a trimesh (positions only; no other vertex properties).

    ``to_mesh64`` keeps double precision, so vertices that manifold3d keeps distinct stay
    distinct when trimesh merges duplicates, and the mesh stays watertight.
    """
    mesh = solid.to_mesh64()
    return trimesh.Trimesh(vertices=np.asarray(mesh.vert_properties)[:, :3], faces=mesh.tri_verts)


def to_object_frame(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """Translate ``mesh`` so its bounding box is centred in x and y and its lowest point is z = 0.

    This is the frame every consumer of an :class:`ObjectAsset` assumes, so that placing an
    object at a table pose (x, y, table height) puts it standing on the table.
    """
    lower, upper = mesh.bounds
    offset = -np.array([(lower[0] + upper[0]) / 2, (lower[1] + upper[1]) / 2, lower[2]])
    framed = mesh.copy()
    framed.apply_translation(offset)
    return framed


def _finish(solid: Manifold) -> trimesh.Trimesh:
    """Convert ``solid`` and put it in the object frame: the last step of every generator."""
    return to_object_frame(to_trimesh(solid))


# ---------------------------------------------------------------------------------------------
# Building blocks
# ---------------------------------------------------------------------------------------------


def _uniform(rng: np.random.Generator, low: float, high: float) -> float:
    """A float drawn uniformly from [low, high) (a plain ``float``, for readable arithmetic)."""
    return float(rng.uniform(low, high))


def _smooth_profile(
    heights: Sequence[float], radii: Sequence[float], points_per_span: int = 6
) -> list[tuple[float, float]]:
    """A lathe outline through the knots (radius, height), eased with a cosine between knots.

    Each span between two knots follows half a cosine wave, so the outline is smooth (zero
    slope at every knot) and never overshoots the knot radii: a vase's waist stays a waist.
    Returns (r, z) points from the bottom knot to the top knot.
    """
    points = [(float(radii[0]), float(heights[0]))]
    for i in range(len(heights) - 1):
        for k in range(1, points_per_span + 1):
            u = k / points_per_span
            ease = (1 - np.cos(np.pi * u)) / 2
            z = heights[i] + (heights[i + 1] - heights[i]) * u
            r = radii[i] + (radii[i + 1] - radii[i]) * ease
            points.append((float(r), float(z)))
    return points


def _lathe(outline: Sequence[tuple[float, float]], segments: int = SEGMENTS) -> Manifold:
    """A solid of revolution about z whose outer silhouette is ``outline``.

    ``outline`` lists (radius, height) points from the bottom edge up to the top edge. The
    profile is closed along the axis, so the solid has flat (or pointed) bottom and top there.
    """
    bottom_z, top_z = outline[0][1], outline[-1][1]
    polygon = [(0.0, bottom_z), *outline, (0.0, top_z)]
    # Turn by half a facet so no vertex lies in the x-z plane, where handles and spouts are
    # centred: coincident vertices would leave boolean slivers thinner than a micron.
    return CrossSection([np.asarray(polygon)]).revolve(segments).rotate((0.0, 0.0, 180 / segments))


def _lathe_cavity(
    outline: Sequence[tuple[float, float]],
    wall: float,
    base: float | None = None,
    segments: int = SEGMENTS,
) -> Manifold:
    """The cavity that hollows ``_lathe(outline)`` into an open-topped vessel.

    The cavity is the outline inset by ``wall`` (a true 2D offset), so the wall is ``wall``
    thick measured normal to the surface everywhere, also on curved and flaring parts. To open
    the top, the outline is first extended upwards, so the inset runs out through the top
    face. ``base`` (default ``wall``) thickens the floor without thinning the side walls.
    Corners are mitred, which (for an inset) only ever thickens the wall there.

    Vessels add their handles and spouts to the solid first and subtract the cavity last, in
    one boolean, which also trims whatever part of a handle would poke into the cavity.
    """
    # Extend the last outline segment straight on, up past the rim. Keeping no vertex at the
    # rim height matters: an inset vertex exactly in the rim plane leaves micron slivers there.
    (r0, z0), (r1, z1) = outline[-2], outline[-1]
    if z1 - z0 <= 0.3 * np.hypot(r1 - r0, z1 - z0):
        raise InvalidInputError("A vessel outline must end in a rising segment (the rim wall).")
    rise = 3 * wall
    right = [*outline[:-1], (r1 + (r1 - r0) * rise / (z1 - z0), z1 + rise)]
    # Mirror the half profile so the inset does not treat the axis as a surface, then keep r >= 0.
    full = [(-r, z) for r, z in reversed(right)] + right
    inset = CrossSection([np.asarray(full)]).offset(-wall, manifold3d.JoinType.Miter, 2.0)
    half_plane = CrossSection.square((_BIG, 2 * _BIG)).translate((0.0, -_BIG))
    # Simplify: the offset can emit points nanometres apart, which become sliver triangles.
    cavity = (inset ^ half_plane).simplify(1e-6).revolve(segments)
    cavity = cavity.rotate((0.0, 0.0, 180 / segments))  # facets aligned with _lathe's
    floor_z = outline[0][1] + (wall if base is None else base)
    return cavity ^ Manifold.cube((2 * _BIG, 2 * _BIG, _BIG)).translate((-_BIG, -_BIG, floor_z))


def _lathe_vessel(
    outline: Sequence[tuple[float, float]], wall: float, base: float | None = None
) -> Manifold:
    """An open-topped vessel of revolution with no attachments; see :func:`_lathe_cavity`."""
    return _lathe(outline) - _lathe_cavity(outline, wall, base)


def _torus(major: float, minor: float) -> Manifold:
    """A ring about the z axis: centre-line radius ``major``, bar radius ``minor``."""
    bar = CrossSection.circle(minor, HANDLE_SEGMENTS).translate((major, 0.0))
    return bar.revolve(SEGMENTS)


def _loop_handle(
    centre_x: float, centre_z: float, major: float, minor: float, stretch: float
) -> Manifold:
    """A vertical ring handle in the x-z plane, centred at (centre_x, 0, centre_z).

    ``stretch`` elongates the ring vertically (a D-shaped mug or pitcher handle). The caller
    unions it with a body whose surface passes near ``centre_x`` and then subtracts the body's
    cavity, which trims away the half of the ring that would otherwise poke into the cavity.
    """
    ring = _torus(major, minor).rotate((90.0, 0.0, 0.0)).scale((1.0, 1.0, stretch))
    return ring.translate((centre_x, 0.0, centre_z))


def _rounded_box(size: tuple[float, float, float], radius: float) -> Manifold:
    """A box of outer dimensions ``size`` (min corner at the origin) with all edges rounded.

    Built as the convex hull of eight corner spheres; ``radius`` must be under half the
    smallest side.
    """
    corners = [
        Manifold.sphere(radius, 16).translate((x, y, z))
        for x in (radius, size[0] - radius)
        for y in (radius, size[1] - radius)
        for z in (radius, size[2] - radius)
    ]
    return Manifold.batch_hull(corners)


def _slab(size: tuple[float, float, float], at: tuple[float, float, float]) -> Manifold:
    """An axis-aligned box of ``size`` whose minimum corner is at ``at``."""
    return Manifold.cube(size).translate(at)


# ---------------------------------------------------------------------------------------------
# Drinkware and vessels (cavities: graspable by the rim wall, one finger inside)
# ---------------------------------------------------------------------------------------------


def make_mug(rng: np.random.Generator) -> trimesh.Trimesh:
    """A straight-sided mug, 7.2-8.8 cm across and 8.5-11 cm tall, with a D-shaped side handle.

    Grasps: the rim wall (4.5-6 mm) or the handle bar (9-12 mm, >= 1.6 cm clear of the body).
    """
    radius = _uniform(rng, 0.036, 0.044)
    height = _uniform(rng, 0.085, 0.11)
    wall = _uniform(rng, 0.0045, 0.006)
    bevel = 0.003
    outline = [(radius - bevel, 0.0), (radius, bevel), (radius, height)]
    cavity = _lathe_cavity(outline, wall, base=_uniform(rng, 0.006, 0.009))

    bar = _uniform(rng, 0.0045, 0.006)
    loop = _uniform(rng, 0.022, 0.027)
    stretch = min(_uniform(rng, 1.05, 1.3), 0.38 * height / (loop + bar))
    handle = _loop_handle(radius, 0.52 * height, loop, bar, stretch)
    return _finish(_lathe(outline) + handle - cavity)


def make_cup(rng: np.random.Generator) -> trimesh.Trimesh:
    """A tapered cup or tumbler without a handle, 8-12.5 cm tall, wider at the rim.

    Grasps: the rim wall, or the 4.8-6.4 cm foot from the side.
    """
    bottom = _uniform(rng, 0.024, 0.032)
    top = _uniform(rng, 0.033, 0.042)
    height = _uniform(rng, 0.08, 0.125)
    wall = _uniform(rng, 0.004, 0.005)
    outline = [(bottom - 0.002, 0.0), (bottom, 0.002), (top, height)]
    return _finish(_lathe_vessel(outline, wall, base=_uniform(rng, 0.006, 0.012)))


def make_bowl(rng: np.random.Generator) -> trimesh.Trimesh:
    """A round bowl 12-16 cm across and 5-8 cm deep, on a flat foot.

    Too wide to grasp across, so it is grasped by its rim: the wall is 5-7 mm thick and the
    rim is near-vertical, so one finger slides down inside and one outside.
    """
    rim = _uniform(rng, 0.06, 0.08)
    height = _uniform(rng, 0.05, 0.08)
    foot = rim * _uniform(rng, 0.4, 0.55)
    wall = _uniform(rng, 0.005, 0.007)
    # A quarter ellipse from the foot up to a vertical rim.
    u = np.linspace(0.0, 1.0, 13)
    outline = [(foot + (rim - foot) * np.sqrt(1 - (1 - t) ** 2), height * t) for t in u]
    return _finish(_lathe_vessel([(float(r), float(z)) for r, z in outline], wall))


def make_vase(rng: np.random.Generator) -> trimesh.Trimesh:
    """A lathe-turned vase 15-22 cm tall: foot, round belly, waisted neck, flared lip, hollow.

    Grasps: around the neck (4-6 cm across) or the lip wall.
    """
    height = _uniform(rng, 0.15, 0.22)
    belly = _uniform(rng, 0.04, 0.058)
    neck = _uniform(rng, 0.02, 0.03)
    lip = neck + _uniform(rng, 0.0, 0.008)
    foot = belly * _uniform(rng, 0.55, 0.8)
    wall = _uniform(rng, 0.004, 0.005)
    knots_z = [0.0, _uniform(rng, 0.3, 0.42) * height, _uniform(rng, 0.75, 0.85) * height, height]
    outline = _smooth_profile(knots_z, [foot, belly, neck, lip])
    return _finish(_lathe_vessel(outline, wall, base=0.008))


def make_pitcher(rng: np.random.Generator) -> trimesh.Trimesh:
    """A jug 14-21 cm tall, slightly tapering, with a tall side handle and a pouring spout.

    Grasps: the handle bar (11-15 mm thick) or the rim wall.
    """
    height = _uniform(rng, 0.14, 0.21)
    bottom = _uniform(rng, 0.045, 0.06)
    top = bottom - _uniform(rng, 0.003, 0.012)
    wall = _uniform(rng, 0.004, 0.005)
    outline = [(bottom - 0.003, 0.0), (bottom, 0.003), (top, height)]
    cavity = _lathe_cavity(outline, wall, base=0.007)

    # The handle's centre sits on the narrowest part of the body it spans, so both of its ends
    # sink into the wall; where the body is wider the ring just sinks in deeper.
    bar = _uniform(rng, 0.0055, 0.0075)
    loop = _uniform(rng, 0.03, 0.038)
    stretch = min(_uniform(rng, 1.4, 1.9), 0.36 * height / (loop + bar))
    centre_z = 0.55 * height
    span_top = min(centre_z + stretch * loop, height)
    centre_x = bottom + (top - bottom) * span_top / height
    handle = _loop_handle(centre_x, centre_z, loop, bar, stretch)

    # Spout: a short open cylinder bulging out of the rim opposite the handle, floored at the
    # bottom, opened into the cavity where it overlaps the wall.
    spout_r = _uniform(rng, 0.012, 0.016)
    spout_depth = _uniform(rng, 0.02, 0.03)
    spout_x = -(top - 0.3 * spout_r)
    lip = 0.003  # the spout rises a little above the rim (and so is not coplanar with it)
    spout = Manifold.cylinder(spout_depth + lip, spout_r, spout_r, SEGMENTS)
    spout = spout.translate((spout_x, 0.0, height - spout_depth))
    # The channel starts `wall` above the spout's floor and runs out past the lip: a trough.
    channel = Manifold.cylinder(spout_depth + lip, spout_r - wall, spout_r - wall, SEGMENTS)
    channel = channel.translate((spout_x, 0.0, height - spout_depth + wall))
    return _finish(_lathe(outline) + handle + spout - channel - cavity)


def make_basket(rng: np.random.Generator) -> trimesh.Trimesh:
    """An open basket, rectangular or round, 7-10 cm deep with an arched handle over the top.

    The arch (10-14 mm bar) is the natural grasp; the 6-8 mm rim wall works too. Total
    height, arch included, stays under 22 cm.
    """
    wall = _uniform(rng, 0.006, 0.008)
    depth = _uniform(rng, 0.07, 0.1)
    round_basket = bool(rng.random() < 0.5)
    if round_basket:
        radius = _uniform(rng, 0.07, 0.09)
        width = 2 * radius
        outer = Manifold.cylinder(depth, radius, radius, SEGMENTS)
        inner = Manifold.cylinder(depth, radius - wall, radius - wall, SEGMENTS)
    else:
        width = _uniform(rng, 0.15, 0.2)
        length = _uniform(rng, 0.11, 0.15)
        outer = _slab((width, length, depth), (-width / 2, -length / 2, 0.0))
        inner_size = (width - 2 * wall, length - 2 * wall, depth)
        inner = _slab(inner_size, (wall - width / 2, wall - length / 2, 0.0))
    cavity = inner.translate((0.0, 0.0, wall))  # a floor `wall` thick; open through the top

    # The arch: the upper half of a ring spanning the width, its ends sunk into the wall tops.
    bar = _uniform(rng, 0.005, 0.007)
    span = width / 2 - wall / 2
    rise = min(_uniform(rng, 0.7, 1.0), (0.215 - depth) / (span + bar))
    ring = _loop_handle(0.0, depth, span, bar, rise)
    arch = ring ^ _slab((2 * _BIG, 2 * _BIG, _BIG), (-_BIG, -_BIG, depth - bar))
    return _finish(outer + arch - cavity)


def make_cooking_pot(rng: np.random.Generator) -> trimesh.Trimesh:
    """A small cooking pot 14-18 cm across and 8-12 cm tall, with two loop handles at the rim.

    Grasps: either handle loop (a 9-11 mm bar, >= 1.5 cm clear of the body) or the rim wall.
    """
    radius = _uniform(rng, 0.07, 0.09)
    height = _uniform(rng, 0.08, 0.12)
    wall = _uniform(rng, 0.004, 0.005)
    outline = [(radius - 0.003, 0.0), (radius, 0.003), (radius, height)]
    cavity = _lathe_cavity(outline, wall, base=0.005)

    bar = _uniform(rng, 0.0045, 0.0055)
    loop = _uniform(rng, 0.021, 0.025)
    handle_z = height - _uniform(rng, 0.012, 0.02)
    handles = [_torus(loop, bar).translate((side * radius, 0.0, handle_z)) for side in (-1, 1)]
    return _finish(_lathe(outline) + handles[0] + handles[1] - cavity)


# ---------------------------------------------------------------------------------------------
# Solid round things (graspable across a diameter of at most ~7.4 cm)
# ---------------------------------------------------------------------------------------------


def make_bottle(rng: np.random.Generator) -> trimesh.Trimesh:
    """A capped drink bottle 17-22 cm tall: body 5.6-7.2 cm across, rounded shoulder, neck.

    Modelled solid (a full bottle). Grasps: around the body or the neck.
    """
    height = _uniform(rng, 0.17, 0.22)
    body = _uniform(rng, 0.028, 0.036)
    neck = _uniform(rng, 0.011, 0.015)
    cap_height = _uniform(rng, 0.012, 0.018)
    shoulder_z = _uniform(rng, 0.55, 0.65) * height
    neck_z = _uniform(rng, 0.78, 0.84) * (height - cap_height)
    outline = [(body - 0.004, 0.0), (body, 0.004)]
    outline += _smooth_profile([shoulder_z, neck_z], [body, neck])
    outline += [(neck, height - cap_height), (neck + 0.002, height - cap_height)]
    outline += [(neck + 0.002, height)]
    return _finish(_lathe(outline))


def make_can(rng: np.random.Generator) -> trimesh.Trimesh:
    """A soda can: 6.5-6.7 cm across, 11.5-15.5 cm tall, with the domed-in top and bottom bevels.

    Modelled solid (a full can). Grasp: across the diameter.
    """
    radius = _uniform(rng, 0.0325, 0.0335)
    height = _uniform(rng, 0.115, 0.155)
    outline = [
        (radius - 0.005, 0.0),
        (radius, 0.007),
        (radius, height - 0.013),
        (radius - 0.0055, height - 0.003),
        (radius - 0.0055, height),
    ]
    return _finish(_lathe(outline))


def make_jar(rng: np.random.Generator) -> trimesh.Trimesh:
    """A closed jar (jam, sauce) 7-14 cm tall, 6-7.2 cm across, with a screw lid on top.

    Modelled solid (a full jar). Grasp: across the body or the lid.
    """
    radius = _uniform(rng, 0.03, 0.036)
    height = _uniform(rng, 0.07, 0.14)
    lid_height = _uniform(rng, 0.01, 0.018)
    lid_radius = radius * _uniform(rng, 0.85, 1.02)
    shoulder = _uniform(rng, 0.005, 0.012)
    glass_top = height - lid_height
    outline = [
        (radius - 0.003, 0.0),
        (radius, 0.003),
        (radius, glass_top - shoulder),
        (lid_radius * 0.95, glass_top),
    ]
    jar = _lathe(outline)
    lid = Manifold.cylinder(lid_height + 0.001, lid_radius, lid_radius, SEGMENTS)
    return _finish(jar + lid.translate((0.0, 0.0, glass_top - 0.001)))


def make_apple(rng: np.random.Generator) -> trimesh.Trimesh:
    """An apple 6.5-7.5 cm across, a little wider at the top, dimpled at both ends, with a stem.

    The stem is a 6 mm stub rather than a realistic 2 mm twig, which would simulate badly.
    """
    half_width = _uniform(rng, 0.0325, 0.0375)
    half_height = half_width * _uniform(rng, 0.82, 0.95)
    dimple = _uniform(rng, 0.004, 0.008)
    outline = []
    for phi in np.linspace(-np.pi / 2, np.pi / 2, 25)[1:-1]:
        r = half_width * np.cos(phi) * (1 + 0.08 * np.sin(phi))
        z = half_height * np.sin(phi)
        z -= np.sign(phi) * dimple * np.exp(-((r / (0.35 * half_width)) ** 2))  # pull the poles in
        outline.append((float(r), float(z)))
    fruit = _lathe(outline)
    top_z = outline[-1][1]
    stem = Manifold.cylinder(0.012, 0.003, 0.0025, 12).translate((0.0, 0.0, top_z - 0.004))
    return _finish(fruit + stem)


def make_ketchup_bottle(rng: np.random.Generator) -> trimesh.Trimesh:
    """A squeeze bottle 15-20 cm tall with an oval body (6-7.2 x 4-5 cm) and a round flip cap.

    Grasp: across the narrow (y) side of the body.
    """
    height = _uniform(rng, 0.15, 0.2)
    half_width = _uniform(rng, 0.03, 0.036)
    half_depth = _uniform(rng, 0.02, 0.025)
    cap_height = _uniform(rng, 0.025, 0.035)
    cap_radius = _uniform(rng, 0.015, 0.019)
    body_top = height - cap_height
    outline = [(half_width - 0.005, 0.0), (half_width, 0.005)]
    outline += _smooth_profile([0.7 * body_top, body_top], [half_width, cap_radius + 0.002])
    body = _lathe(outline).scale((1.0, half_depth / half_width, 1.0))
    cap = Manifold.cylinder(cap_height + 0.002, cap_radius, 0.8 * cap_radius, SEGMENTS)
    return _finish(body + cap.translate((0.0, 0.0, body_top - 0.002)))


# ---------------------------------------------------------------------------------------------
# Boxes and blocks (graspable across their thinnest side)
# ---------------------------------------------------------------------------------------------


def make_box(rng: np.random.Generator) -> trimesh.Trimesh:
    """A small packaged box (tea, crackers, butter): thinnest side 4.5-6.8 cm, 5-14 cm tall.

    The thinnest side stays 6 mm under the 7.4 cm the open hand can straddle, so the box can
    be picked from above as it stands (it is too low to be gripped across its height
    without the fingertips hitting the table).
    """
    thin = _uniform(rng, 0.045, 0.068)
    wide = _uniform(rng, thin, 0.13)
    height = _uniform(rng, 0.05, 0.14)
    return _finish(_slab((wide, thin, height), (0.0, 0.0, 0.0)))


def make_cereal_box(rng: np.random.Generator) -> trimesh.Trimesh:
    """A cereal box standing upright, scaled so its thinnest side (4.5-6 cm) fits the gripper.

    A real box is about 7 x 19 x 28 cm; this one is 4.5-6 x 12-17 x 17-22 cm.
    """
    thin = _uniform(rng, 0.045, 0.06)
    wide = _uniform(rng, 0.12, 0.17)
    height = _uniform(rng, 0.17, 0.22)
    return _finish(_slab((wide, thin, height), (0.0, 0.0, 0.0)))


def make_milk_carton(rng: np.random.Generator) -> trimesh.Trimesh:
    """A gable-top carton: a 6-7.2 cm square body, a pitched roof along y and a sealed top fin.

    Grasp: across the body (the fin, 6 mm thick, works too).
    """
    side = _uniform(rng, 0.06, 0.072)
    body_height = _uniform(rng, 0.11, 0.15)
    gable = _uniform(rng, 0.02, 0.03)
    fin_height = _uniform(rng, 0.008, 0.012)
    fin_thickness = 0.006
    # The carton's end wall, drawn in the x-z plane, then extruded along y.
    end_wall = [
        (-side / 2, 0.0),
        (side / 2, 0.0),
        (side / 2, body_height),
        (0.0, body_height + gable),
        (-side / 2, body_height),
    ]
    carton = CrossSection([np.asarray(end_wall)]).extrude(side).rotate((90.0, 0.0, 0.0))
    fin_bottom = body_height + gable - 0.005  # sunk into the roof so the two fuse
    fin = _slab(
        (fin_thickness, side, body_height + gable + fin_height - fin_bottom),
        (-fin_thickness / 2, -side, fin_bottom),
    )
    return _finish(carton + fin)


def make_bread(rng: np.random.Generator) -> trimesh.Trimesh:
    """A small loaf (a baguette section or bun loaf): 6-6.8 cm wide, 12-20 cm long, domed top.

    The convex hull of low, tight bottom corners and high, broad top spheres gives the flat
    base and rounded crust of a baked loaf.
    """
    length = _uniform(rng, 0.12, 0.2)
    # Below 6.8 cm wide and at least 6 cm tall: the domed top leaves its sides vertical
    # enough for fingers to pinch from above, clear of the table.
    width = _uniform(rng, 0.06, 0.068)
    height = _uniform(rng, 0.06, 0.08)
    base_r = 0.008
    # Half-width of the crust's dome; near width / 2 the loaf's sides stay steep enough
    # for a pinch from above to hold (at 0.38 to 0.46 only 1% of pinches held).
    crown_r = width * _uniform(rng, 0.45, 0.49)
    crown_h = 0.45 * height  # vertical semi-axis; keeps the dome clear of the flat base
    corners = [
        Manifold.sphere(base_r, 16).translate((x, y, base_r))
        for x in (base_r, length - base_r)
        for y in (base_r, width - base_r)
    ]
    crown = [
        Manifold.sphere(crown_r, 24)
        .scale((1.0, 1.0, crown_h / crown_r))
        .translate((x, width / 2, height - crown_h))
        for x in (crown_r, length - crown_r)
    ]
    return _finish(Manifold.batch_hull(corners + crown))


def make_sponge(rng: np.random.Generator) -> trimesh.Trimesh:
    """A kitchen sponge lying flat: 9-12 x 6-7.2 cm, 2.5-4 cm thick, with rounded edges."""
    size = (_uniform(rng, 0.09, 0.12), _uniform(rng, 0.06, 0.072), _uniform(rng, 0.025, 0.04))
    return _finish(_rounded_box(size, _uniform(rng, 0.003, 0.006)))


def make_magnet(rng: np.random.Generator) -> trimesh.Trimesh:
    """A fridge magnet lying flat: a rounded block 3.5-6 x 3-5 cm, 1-1.5 cm thick.

    Deliberately lower than the 2 cm the other objects keep to: that is what a fridge magnet
    is. Grasp: across its footprint, fingertips at table level.
    """
    size = (_uniform(rng, 0.035, 0.06), _uniform(rng, 0.03, 0.05), _uniform(rng, 0.01, 0.015))
    return _finish(_rounded_box(size, _uniform(rng, 0.003, 0.0045)))
