#!/bin/bash
# Written by effort sweep: one evaluation of a point. Every path and argument is single-quoted:
# a folder may hold any character.
exec >> @LOG_QUOTED@ 2>&1
echo "=== slurm job $SLURM_JOB_ID on $(hostname) ($(date -u '+%Y-%m-%d %H:%M:%S UTC')) ==="
echo @COMMAND_LINE_QUOTED@
export OMP_NUM_THREADS=@THREADS@
@COMMAND@
code=$?
echo "$code" > @RECORD_QUOTED@"$SLURM_JOB_ID"
exit $code
