# The paper's reproduction of a study with `paper: KIND` (docs/reproduction.md): after its runs,
# bandsim.paper.make measures them, with the runs the study lacks read from the kept files of
# docs/data, and writes results/<study>/paper/: the record (KIND.json), its tables (KIND.md) and
# its figures.

# where the runs the study lacks are found: the kept files, each with its maps and merging shares
PAPER_KEPT = [str(Path(workflow.basedir) / "docs" / "data" / d) for d in
              ("reproduce", "reproduce_explicit", "reproduce_seeds", "reproduce_core", "explicit_slice")]


if STUDY.paper:

    rule paper:
        input:
            expand(f"{R}/runs/{{run}}/cs.nc", run=RUNS),
        output:
            STUDY.paper_files(),
        params:
            kind=STUDY.paper,
            folders=[R] + PAPER_KEPT,
            out=f"{R}/paper",
        log:
            f"{R}/logs/paper.log",
        resources:
            runtime=60,
            mem_mb=8000,
        script:
            "../scripts/paper.py"
