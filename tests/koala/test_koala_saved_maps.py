"""The learned maps `koala reproduce` saves keep the map specs' comments and load to the maps it learned."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import bprog
from koala.experiment.reproduce import KINDS, _prediction_terms, _save_maps, _sensor_model
from bprog.progress import Progress
from sameprogram import assert_same_program, spec_comments

NAMES = {"plain": "proximity_map.yaml", "circular": "proximity_map_circular.yaml"}



def test_the_saved_learned_maps_keep_the_specs_comments(tmp_path, learned_koala):
    config = replace(learned_koala["config"], dts_ms=(900,), main_dt_ms=900)
    for sub in ("data", "learned"):
        (tmp_path / sub).mkdir()
    bar = lambda label, total: Progress(label, total, enabled=False)  # noqa: E731
    sensed = _sensor_model(config, np.random.default_rng(5), tmp_path, bar)  # phase 1 as reproduce runs it
    learned, _, counts = _prediction_terms(config, learned_koala["plain_series"], sensed, bar)  # phase 3
    main = {kind: learned[kind][900] for kind in KINDS}
    _save_maps(main, tmp_path / "learned", config)
    placements = (tmp_path / "data" / "sensor_placements.csv").read_text().count("\n") - 1
    for kind, spec in (("plain", config.map_spec), ("circular", config.circular_map_spec)):
        text = (tmp_path / "learned" / NAMES[kind]).read_text()
        source = spec.read_text()
        for comment in spec_comments(source):
            assert comment in text, comment
        assert source[:source.index("forms:")] in text  # header comments, variables, decomposition: as written
        assert text.count(f") from data/sensor_placements.csv: {placements} rows\n") == 16  # each sensor term
        assert f") from data/exploration_series.csv (lag {config.lag_of(900)}): {counts['900']} rows\n" in text
        assert_same_program(bprog.load(tmp_path / "learned" / NAMES[kind]), main[kind], rtol=1e-15)
