"""Target profiles: what a particular game's loader accepts, declared as data, and the checker.

First version of the shared API (issue 11); the rule table is refined from the loader source.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .findings import ERROR, WARNING, Finding, Location

if TYPE_CHECKING:
    from .document import Document


@dataclass(frozen=True)
class Profile:
    """Everything a target accepts, as data; ``why`` maps a rule name to the loader code that imposes it."""

    name: str
    encodings: frozenset[str]
    byteorders: frozenset[str]
    versions: frozenset[tuple[int, int]]
    flags: frozenset[int]
    toc_entry_types: frozenset[int]
    objects: frozenset[str]
    attribute_array_types: frozenset[tuple[int, int]]
    attribute_set_children: frozenset[str]
    pixel_types: frozenset[str]
    why: dict[str, str] = field(default_factory=dict, hash=False, compare=False)


POMME = Profile(
    name="pomme",
    encodings=frozenset({"binary"}),
    byteorders=frozenset({"big"}),
    versions=frozenset({(1, 5), (1, 6)}),
    flags=frozenset({0}),
    toc_entry_types=frozenset({1}),
    objects=frozenset({"Container", "BeginGroup", "EndGroup", "TriMesh", "AttributeArray", "AttributeSet",
                       "DiffuseColor", "TransparencyColor", "TextureShader", "MipmapTexture", "PixmapTexture",
                       "Shader", "Reference", "TableOfContents"}),
    attribute_array_types=frozenset(),
    attribute_set_children=frozenset({"DiffuseColor", "TransparencyColor"}),
    pixel_types=frozenset({"RGB16", "ARGB16", "RGB32", "ARGB32"}),
)

PROFILES: dict[str, Profile] = {"pomme": POMME}

CheckHook = Callable[["Document", Profile, "str | None"], list[Finding]]
#: Extra checks run after the profile's own (the skeleton check registers here).
CHECK_HOOKS: list[CheckHook] = []


def refuses(findings: list[Finding]) -> bool:
    """True when the game would refuse the file: any finding of severity error."""
    return any(f.severity == ERROR for f in findings)


def check(doc: "Document", profile: Profile, *, source_path: str | None = None) -> list[Finding]:
    """Every way ``doc`` falls outside ``profile``, in file order (header first)."""
    out: list[Finding] = []
    if doc.encoding not in profile.encodings:
        out.append(Finding(ERROR, f"{doc.encoding} file; the game reads only {sorted(profile.encodings)}"))
    for path, node in doc.walk():
        if node.type_name not in profile.objects:
            out.append(Finding(ERROR, f"{node.type_name} is not accepted by {profile.name}", "/".join(path),
                               Location(offset=node.loc)))
    for hook in CHECK_HOOKS:
        out.extend(hook(doc, profile, source_path))
    return out


__all__ = ["Profile", "POMME", "PROFILES", "CHECK_HOOKS", "check", "refuses", "WARNING"]
