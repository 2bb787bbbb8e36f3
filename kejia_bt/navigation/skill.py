"""The ``navigate(P)`` skill: drive to place P through the world's navigation stack, one step a tick."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol, runtime_checkable

from kejia_bt.errors import KejiaError, close_matches
from kejia_bt.navigation.geometry import Pose2D, Rect
from kejia_bt.navigation.navigator import Approach, Navigator, NavState
from kejia_bt.skills.base import Skill, SkillStatus


@runtime_checkable
class NavigationWorld(Protocol):
    """What a world offers :class:`NavigateSkill`.

    Attributes:
        navigator: the navigation stack, bound to the world's base (it persists between skills,
            so the localiser keeps tracking).
        places: the map-frame pose of each place the domains name ("table": in front of the
            table, facing it); rooms may be places too.
        regions: named areas ("bedroom") that "don't enter" constraints refer to.
        forbidden_regions: the names of the regions the robot may not enter now.
    """

    navigator: Navigator
    places: Mapping[str, Pose2D]
    regions: Mapping[str, Rect]
    forbidden_regions: Sequence[str]

    def prepare_to_drive(self) -> Approach | None:
        """Make the robot safe to drive (fold an arm in); called as each drive starts. Returns
        how the drive must leave and reach furniture (None: as the path goes)."""
        ...

    def stow_arm(self) -> Skill | None:
        """A skill (started) that folds an arm left out (a failed skill stopped it where it was)
        in along a planned path, for navigate to run before it drives; None when nothing is out."""
        ...


class NavigateSkill(Skill):
    """``navigate(P)``: drive to ``places[P]``; each step is one control step of the navigator.

    Succeeds when the base stands at the place (within the navigator's acceptance: 2 cm,
    1.5 deg by default); fails with the navigator's reason ("no path ...", "blocked ...",
    "lost ...", "timed out ..."). An arm a failed skill left out is first folded in by the
    world's :meth:`NavigationWorld.stow_arm` skill; when that fails, so does the drive (with the
    arm out, the base would drag what the hand is in). Stopping cancels the drive and stops the base. An unknown
    place or region is a fault (:class:`~kejia_bt.errors.KejiaError`), not a failure.
    """

    name = "navigate"

    def on_start(self) -> None:
        world = self.world
        if not isinstance(world, NavigationWorld):
            raise KejiaError(f"navigate needs a world with a navigator, places and regions; {type(world).__name__} has none")
        if not self.args:
            raise KejiaError(f"{self.action}: navigate takes the place to drive to, e.g. navigate(table)")
        place = self.args[0]
        if place not in world.places:
            raise KejiaError(f"{self.action}: {type(world).__name__} has no pose for place {place!r}{close_matches(place, world.places)}")
        forbidden = []
        for name in world.forbidden_regions:
            if name not in world.regions:
                raise KejiaError(f"{self.action}: no region {name!r} to keep out of{close_matches(name, world.regions)}")
            forbidden.append(world.regions[name])
        self.nav: Navigator = world.navigator
        self.place = place
        self.forbidden = forbidden
        self.stowing = world.stow_arm()
        if self.stowing is None:
            self._drive()
        else:
            self.feedback = f"{self.action}: folding the arm in first"

    def _drive(self) -> None:
        approach = self.world.prepare_to_drive()
        self.nav.go_to(self.world.places[self.place], self.place, self.forbidden, approach)
        self.feedback = self.nav.feedback

    def on_step(self) -> SkillStatus:
        if self.stowing is not None:
            status = self.stowing.step()
            self.feedback = f"{self.action}: folding the arm in first ({self.stowing.feedback})"
            if status is SkillStatus.RUNNING:
                return SkillStatus.RUNNING
            failure, self.stowing = self.stowing.failure, None
            if status is SkillStatus.FAILURE:  # (driving off with the arm out drags what it is in)
                return self.fail(f"{self.action}: the arm cannot be folded in to drive ({failure})")
            self._drive()
            return SkillStatus.RUNNING
        return navigator_step(self, self.nav, self.place)

    def on_stop(self) -> None:
        if self.stowing is not None:
            self.stowing.stop()
            self.stowing = None
            return
        self.nav.cancel()


def navigator_step(skill: Skill, nav: Navigator, place: str) -> SkillStatus:
    """One control step of ``nav`` for a navigate skill: its feedback and progress, and a
    failure that says why (the navigator's reason, or a cancel)."""
    state = nav.step()
    skill.feedback = nav.feedback
    skill.progress = nav.progress
    if state is NavState.SUCCEEDED:
        return SkillStatus.SUCCESS
    if state is NavState.FAILED:
        return skill.fail(f"navigate({place}) failed: {nav.failure}")
    if state is NavState.IDLE:
        return skill.fail(f"navigate({place}) was cancelled")
    return SkillStatus.RUNNING
