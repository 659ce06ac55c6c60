#!/usr/bin/env bash
# Slurm job array: one training set made by N shards of `weldcheck generate`, each on its own
# node, all writing into one folder (shard K makes records K, K+N, K+2N, … and its own
# manifest_K_of_N.csv, so the shards never write the same file).
#
#   sbatch --array=0-15 scripts/generate-set.slurm 192000 1 /scratch/$USER/sets/s1
#
# Arguments: COUNT (records in the whole set), SEED, OUT (a folder on a shared file system).
# FORMAT=parquet in the environment makes one Parquet file per shard instead of a CSV per record.
# The array's size is the shard count: --array=0-(N-1). Every shard is reproducible on its own:
# a failed task can be resubmitted alone (sbatch --array=7 …) and makes the same bytes.
#SBATCH --job-name=weldcheck-generate
#SBATCH --cpus-per-task=8
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=%x-%A_%a.log
set -euo pipefail

count=${1:?usage: sbatch --array=0-(N-1) generate-set.slurm COUNT SEED OUT}
seed=${2:?SEED}
out=${3:?OUT}
shard=${SLURM_ARRAY_TASK_ID:?run this under sbatch --array}
shards=${SLURM_ARRAY_TASK_COUNT:?run this under sbatch --array}

# The binary: `cargo build --release` once on a login node, then point WELDCHECK at it.
weldcheck=${WELDCHECK:-target/release/weldcheck}

# rayon uses the cores Slurm gave this task.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
exec "$weldcheck" generate --count "$count" --seed "$seed" --out "$out" --shard "$shard/$shards" --format "${FORMAT:-csv}"
