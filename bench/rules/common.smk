# Helpers of the rules: which case, group or record a wildcard names (clear errors if unknown).


def packing_case(wc):
    """The case that settles the packing (fidelity, packing)."""
    key = (wc.fidelity, wc.packing)
    if key not in SUITE.packings:
        raise ValueError(f"no packing {wc.packing} at fidelity {wc.fidelity} in the bench config")
    return SUITE.packings[key]


def flow_group(wc):
    """The flows of a study that start from the packing (fidelity, packing)."""
    key = (wc.fidelity, wc.packing)
    if key not in SUITE.groups.get(wc.study, {}):
        raise ValueError(f"study {wc.study} has no runs from packing {wc.fidelity}/{wc.packing}")
    return SUITE.groups[wc.study][key]


def stability_case(wc):
    """The case of one stability run (fidelity = the cell's generated one)."""
    key = (wc.fidelity, wc.packing)
    if key not in SUITE.stability_runs:
        raise ValueError(f"no stability run {wc.fidelity}/{wc.packing} in bench.studies.stability")
    return SUITE.stability_runs[key]


def group_records(study):
    """Records of every flow group of ``study`` (empty if the study is not configured)."""
    return [g.record for g in SUITE.groups.get(study, {}).values()]
