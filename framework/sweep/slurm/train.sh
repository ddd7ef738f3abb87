#!/bin/bash
# Written by effort sweep: the training of the points listed in @LIST@, one array task per line.
DIR=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" @LIST_QUOTED@)
[ -n "$DIR" ] || { echo "array task $SLURM_ARRAY_TASK_ID has no point" >&2; exit 2; }
ID="${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}"
exec >> "$DIR/train.log" 2>&1
echo "=== slurm job $ID on $(hostname): effort train $DIR/point.yaml ($(date -u '+%Y-%m-%d %H:%M:%S UTC')) ==="
export OMP_NUM_THREADS=@THREADS@
# Rank 0 runs on the allocation's first node; its address is the one Slurm reaches it by.
first=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
addr=$(scontrol -o show node "$first" | sed -n 's/.* NodeAddr=\([^ ]*\).*/\1/p')
export MASTER_ADDR="${addr:-$first}"
# srun is given the cores per task itself: since Slurm 22.05 it does not take sbatch's.
srun --kill-on-bad-exit=1 --cpus-per-task=@THREADS@ @TRAIN@ "$DIR/point.yaml" --run-dir "$DIR" --resume auto --threads @THREADS@
code=$?
echo "$code" > "$DIR/slurm-exit-$ID"
exit $code
