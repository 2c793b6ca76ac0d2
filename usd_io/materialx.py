"""MaterialX looks (`.mtlx` files referenced from USD): where their materials are on the stage.

The PyPI usd-core has no MaterialX file-format plugin: a reference or payload to a `.mtlx`
composes to nothing (composition error InvalidAssetPath). `Looks` finds those arcs, reads each
document once with the `materialx` package, and places its materials where USD's usdMtlx plugin
would: a document is seen as a layer whose materials are `/MaterialX/Materials/<name>` (default
prim `/MaterialX`), so an arc `@look.mtlx@</MaterialX/Materials>` on `/Asset/Looks` puts the
material `M` at `/Asset/Looks/M`. A binding to that path then resolves to the document's material,
which `usd_io.mtlx_surface` maps onto the material table (docs/usd_mapping.md, MaterialX).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pxr import Pcp, Sdf, Usd

from usd_io.report import Report

if TYPE_CHECKING:   # the annotations only; Looks._read imports MaterialX when a stage has looks
    import MaterialX as mx

MTLX_SUFFIX = ".mtlx"
#: Where usdMtlx puts a document's default prim and its materials (the arc's target is relative to these).
DOCUMENT_ROOT = Sdf.Path("/MaterialX")
MATERIALS_SCOPE = DOCUMENT_ROOT.AppendChild("Materials")


@dataclass(frozen=True)
class Arc:
    """One reference or payload from a stage prim to a MaterialX document."""

    prim: Sdf.Path      # the referencing prim, on the stage
    file: str           # the document, anchored to the layer that authored the arc
    target: Sdf.Path    # the arc's prim path inside the document's layer form


@dataclass(frozen=True)
class Look:
    """One material of a document, at its stage path."""

    arc: Arc
    path: str
    node: mx.Node
    document: mx.Document   # held: MaterialX elements cannot outlive their document

    def where(self) -> str:
        return f"MaterialX {self.arc.file}: material {self.path}"


def mtlx_arcs(prim: Usd.Prim) -> list[Arc]:
    """The references and payloads of `prim` (any layer of its prim stack) that target a `.mtlx`."""
    arcs = []
    for spec in prim.GetPrimStack():
        items = [*spec.referenceList.GetAddedOrExplicitItems(), *spec.payloadList.GetAddedOrExplicitItems()]
        for item in items:
            if item.assetPath.lower().endswith(MTLX_SUFFIX):
                file = Sdf.ComputeAssetPathRelativeToLayer(spec.layer, item.assetPath)
                target = item.primPath if not item.primPath.isEmpty else DOCUMENT_ROOT
                arcs.append(Arc(prim.GetPath(), file, target))
    return arcs


def is_mtlx_error(stage: Usd.Stage, error) -> bool:
    """Whether a composition error is an unreadable arc to a `.mtlx` (`Looks` reports those itself)."""
    if not isinstance(error, Pcp.ErrorInvalidAssetPath):
        return False
    prim = stage.GetPrimAtPath(error.rootSite.path)
    text = str(error)
    return bool(prim) and any(f"{os.path.basename(arc.file)}@" in text for arc in mtlx_arcs(prim))


class Looks:
    """The materials of every MaterialX document the stage references, by stage path."""

    def __init__(self, stage: Usd.Stage, report: Report):
        self._report = report
        self._looks: dict[str, Look] = {}
        self._arcs: list[Arc] = []
        documents: dict[str, mx.Document | None] = {}
        for error in stage.GetCompositionErrors():
            if not is_mtlx_error(stage, error):
                continue
            for arc in mtlx_arcs(stage.GetPrimAtPath(error.rootSite.path)):
                if arc.file not in documents:
                    documents[arc.file] = self._read(arc)
                if documents[arc.file] is not None and arc not in self._arcs:
                    self._arcs.append(arc)
                    self._place(arc, documents[arc.file])

    def __bool__(self) -> bool:
        return bool(self._arcs)

    def _read(self, arc: Arc) -> mx.Document | None:
        """The document, or None after one warning naming the file and the referencing prim."""
        if not os.path.isfile(arc.file):
            self._report.warn(f"MaterialX file {arc.file} referenced by {arc.prim} does not exist: the "
                              "materials bound from it are missing")
            return None
        import MaterialX as mx   # here, not at the top: a stage without MaterialX looks never loads it
        doc = mx.createDocument()
        try:
            mx.readFromXmlFile(doc, arc.file)
        except Exception as exc:  # ExceptionParseError and friends (MaterialX raises its own types)
            why = str(exc).replace(f" in {arc.file}", "")
            self._report.warn(f"MaterialX file {arc.file} referenced by {arc.prim} cannot be read ({why}): "
                              "the materials bound from it are missing")
            return None
        return doc

    def _place(self, arc: Arc, doc: mx.Document) -> None:
        for node in doc.getMaterialNodes():
            virtual = MATERIALS_SCOPE.AppendChild(node.getName())
            if virtual.HasPrefix(arc.target):
                path = str(virtual.ReplacePrefix(arc.target, arc.prim))
                self._looks.setdefault(path, Look(arc, path, node, doc))

    def find(self, path: str, bound: str) -> Look | None:
        """The look at material path `path` (bound to the prim `bound`); a path under a referencing prim
        that its document does not define is warned."""
        if path in self._looks:
            return self._looks[path]
        for arc in self._arcs:
            if Sdf.Path(path).HasPrefix(arc.prim):
                self._report.note(f"MaterialX file {arc.file} referenced by {arc.prim} defines no material "
                                  f"at {path}: drawn with the display colour or the default material", bound)
        return None
