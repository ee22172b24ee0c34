"""The ``taichi-gcm table2`` command line: its flags and the campaign they run
(argparse lives in the CLI modules only; cli/__init__.py dispatches here, studies/campaign.py does the work)."""
from __future__ import annotations

from pathlib import Path

from taichi_gcm.cli.common import out_dir, positive
from taichi_gcm.engine.schema import CRACKED_CONTACTS, DEFAULT_CRACKED_CONTACT
from taichi_gcm.errors import InputError


def add_arguments(t2) -> None:
    """The ``table2`` flags."""
    t2.add_argument("--sets", default="GCM-A1,GCM-A2,GCM-B1,GCM-B2,GCM-A3")
    t2.add_argument("--out", default="runs/table2")
    t2.add_argument("--overwrite", action="store_true", help="redo runs whose directory holds a finished run of "
                    "other settings (refused otherwise; finished runs of the same settings are always reused)")
    t2.add_argument("--workers", type=positive(int, "--workers"), default=1)
    t2.add_argument("--scheduler", default=None, help="Dask scheduler address (tcp://host:8786)")
    t2.add_argument("--batch", type=positive(int, "--batch"), default=1,
                    help="step up to this many runs that can share a kernel together, one launch per step "
                    "(a set's triaxials; its uniaxial and Brazilian tests); the same numbers as alone. For a GPU: "
                    "on the CPU it does not pay (docs/performance.md, 'Many specimens at once')")
    t2.add_argument("--confinements", default="5,10,20,40", help="triaxial confinements, MPa")
    t2.add_argument("--assembly", default=None, help="cylinder assembly for every set (default: each set's)")
    t2.add_argument("--disc", default=None, help="Brazilian disc assembly for every set")
    t2.add_argument("--layout", default="gcm5")
    t2.add_argument("--cracked-contact", default=DEFAULT_CRACKED_CONTACT, choices=CRACKED_CONTACTS)
    t2.add_argument("--rate", type=positive(float, "--rate"), default=None)
    t2.add_argument("--brazilian-rate", type=positive(float, "--brazilian-rate"), default=None)


def run(args) -> int:
    """Run (or reuse) the campaign, draw each set's envelope, print table2.md."""
    from taichi_gcm.studies.campaign import PAPER_TABLE2, ROCK, CampaignSettings, run_campaign
    try:
        confinements = tuple(float(c) for c in args.confinements.split(",") if c.strip())
    except ValueError:
        raise InputError(f"--confinements must be numbers in MPa separated by commas, got {args.confinements!r}")
    if not confinements or min(confinements) <= 0:
        raise InputError("--confinements needs at least one confinement > 0 MPa")
    settings = CampaignSettings(sets=tuple(s.strip() for s in args.sets.split(",") if s.strip()),
                                confinements_MPa=confinements, assembly=args.assembly, disc=args.disc,
                                layout=args.layout, cracked_contact=args.cracked_contact, rate=args.rate,
                                brazilian_rate=args.brazilian_rate)
    from taichi_gcm.studies.campaign import check_campaign
    from taichi_gcm.runner.request import check_out_dir
    check_campaign(settings, args.workers, args.scheduler)  # every run's inputs, before the first starts
    check_out_dir(out_dir(args.out))
    table = run_campaign(settings, args.out, workers=args.workers, scheduler=args.scheduler, overwrite=args.overwrite,
                         batch=args.batch)
    try:
        from taichi_gcm.render import plot_envelope
        for name, row in table["sets"].items():
            pts = list(zip(row["peaks"]["sigma3_MPa"], row["peaks"]["sigma1_MPa"]))
            paper = PAPER_TABLE2.get(name)
            plot_envelope(pts, None, Path(args.out) / f"envelope_{name}.png",
                          paper={"phi": paper["phi_deg"], "c": paper["c_MPa"]} if paper else None,
                          rock={"phi": ROCK["phi_deg"], "c": ROCK["c_MPa"]})
    except ImportError:                                      # pragma: no cover
        pass
    print((Path(args.out) / "table2.md").read_text())
    return 0
