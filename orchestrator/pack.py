"""Pack a loose .ssd and the FMUs it names into an SSP archive.

The archive holds SystemStructure.ssd with every component's source rewritten to
resources/<file>.fmu, and those FMUs (and any parameter-binding .ssv files) under resources/.
Only files under `root` (default: the current folder) are packed, and a component's source
must be an FMU: an .ssd naming `/etc/passwd` or `../../.ssh/id_rsa` cannot carry it into an
archive that is then handed on. The archive is written whole or not at all.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from lxml import etree

from orchestrator.errors import SystemProblems
from orchestrator.paths import replace_whole
from orchestrator.safety import check_fmu
from orchestrator.ssd_xml import SSD_NS, read_ssd_xml


def _is_fmu(path: Path) -> bool:
    """Is path a zip archive with a modelDescription.xml?"""
    if not zipfile.is_zipfile(path):
        return False
    with zipfile.ZipFile(path) as zf:
        return "modelDescription.xml" in zf.namelist()


def pack(ssd: str | Path, target: str | Path, root: str | Path | None = None) -> Path:
    """Write target (.ssp) from ssd; returns its path.

    Parameters
    ----------
    ssd : str or Path
        The loose .ssd; its sources are relative to its folder.
    target : str or Path
        The archive to write.
    root : str or Path, optional
        Every source must lie under this folder (default: the current folder).

    Raises
    ------
    SystemProblems
        Listing every source that is missing, outside root, not an FMU, or named as another.
    """
    ssd, target = Path(ssd), Path(target)
    top = Path(root or Path.cwd()).resolve()
    tree = read_ssd_xml(ssd)
    resources: dict[str, Path] = {}
    problems = []
    for tag, attr in (("Component", "source"), ("ParameterBinding", "source")):
        for el in tree.iter(f"{{{SSD_NS}}}{tag}"):
            source = el.get(attr)
            if not source:
                continue
            path = (ssd.parent / source).resolve()
            where = f"{ssd}: {tag} {el.get('name', '')}: source {source}"
            if not path.is_relative_to(top):
                problems.append(f"{where}: refused, {path} is outside {top} (pack from a "
                                "folder that holds the system's files, or give --root)")
                continue
            if not path.is_file():
                problems.append(f"{where}: {path} not found")
                continue
            if tag == "Component":
                if not _is_fmu(path):
                    problems.append(f"{where}: {path} is not an FMU")
                    continue
                check_fmu(path)
            name = f"resources/{path.name}"
            if resources.get(name, path) != path:
                problems.append(f"{ssd}: two different files named {path.name}")
                continue
            resources[name] = path
            el.set(attr, name)
    if problems:
        raise SystemProblems(problems)
    with replace_whole(target) as tmp, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd",
                    etree.tostring(tree, xml_declaration=True, encoding="UTF-8"))
        for name, path in sorted(resources.items()):
            zf.write(path, name)
    return target
