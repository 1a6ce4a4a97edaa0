"""Gather per-batch shards into one artifact; counts are summed, provenance kept (io.merged_shard_meta)."""
import pandas as pd

from neoflyby.io import merged_shard_meta, read_meta, write_parquet
from neoflyby.runlog import rule_logging

sm = snakemake  # noqa: F821
with rule_logging(sm.log[0], f"gather {sm.params.artifact}") as log:
    frames, metas = [], []
    for path in sm.input:
        frames.append(pd.read_parquet(path))
        metas.append(read_meta(path))
        log.info("read %s: %d rows", path, len(frames[-1]))
    frames = [f for f in frames if len(f)] or frames[:1]
    df = pd.concat(frames, ignore_index=True).sort_values(list(sm.params.sort_by)).reset_index(drop=True)
    meta = merged_shard_meta(metas)
    write_parquet(df, sm.output[0], meta)
    log.info("wrote %s: %d rows from %d shards; counts %s", sm.output[0], len(df), len(sm.input), meta["counts"])
