"""Report stage: the self-contained HTML report (``stage``), its tours/mass section (``tours``) and the reproduction table (``reproduction``)."""
