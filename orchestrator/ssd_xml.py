"""The SSP XML that the orchestrator reads itself, with lxml, besides FMPy's reading.

The diagram and the packer need the SSD as XML (geometry, sources to rewrite), which FMPy's
`read_ssd` does not keep. This module holds the SSP namespaces and the one reader they use:
it refuses a DOCTYPE as `orchestrator.safety.check_xml` does for every file FMPy parses, and
its parser loads no DTD, resolves no entity and touches no network. A file that is not an
SSD (a folder, not a zip, no SystemStructure.ssd, not well-formed, another root element) is
a `SystemProblems` naming it.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from lxml import etree

from orchestrator.errors import SystemProblems
from orchestrator.safety import check_xml

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
NS = {"ssd": SSD_NS, "ssc": SSC_NS}
"""The SSP 1.0 namespaces by their usual prefixes."""

SAFE_PARSER = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False)


def read_ssd_xml(path: str | Path) -> etree._ElementTree:
    """Parse a loose .ssd, or the SystemStructure.ssd inside an .ssp, into an lxml tree.

    Raises
    ------
    SystemProblems
        When the file is missing, a folder, not a zip (.ssp), has no SystemStructure.ssd,
        has a DOCTYPE (`HostileXml`), is not well-formed or is not an SSD.
    """
    path = Path(path)
    if path.is_dir():
        raise SystemProblems([f"{path}: is a folder; give an .ssp archive or an .ssd file"])
    if not path.is_file():
        raise SystemProblems([f"{path}: no such file"])
    where = str(path)
    if path.suffix.lower() == ".ssp":
        if not zipfile.is_zipfile(path):
            raise SystemProblems([f"{path}: not an SSP archive (not a zip file)"])
        with zipfile.ZipFile(path) as zf:
            if "SystemStructure.ssd" not in zf.namelist():
                raise SystemProblems([f"{path}: not an SSP archive (no SystemStructure.ssd)"])
            data = zf.read("SystemStructure.ssd")
        where = f"{path}: SystemStructure.ssd"
    else:
        data = path.read_bytes()
    check_xml(data, where)
    try:
        root = etree.fromstring(data, SAFE_PARSER)
    except (etree.XMLSyntaxError, ValueError) as e:
        raise SystemProblems([f"{where}: not well-formed XML ({e})"]) from None
    if root is None or root.tag != f"{{{SSD_NS}}}SystemStructureDescription":
        tag = None if root is None else root.tag
        raise SystemProblems([f"{where}: not an SSP System Structure Description (its root "
                              f"element is {tag})"])
    return etree.ElementTree(root)
