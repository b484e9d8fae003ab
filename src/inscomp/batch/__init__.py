"""Many logs at once: any command of inscomp over files, globs and lists, on Dask.

``inscomp batch COMMAND INPUTS... --out DIR`` runs ``COMMAND`` on every log, each as one
task on a Dask cluster (a local one by default, a running one by address), and writes
``DIR/<name>.<ext>`` per log (byte for byte what the single command writes), a summary
(``summary.csv``, ``summary.parquet``) and a page (``index.html``). A bad log fails alone;
``--resume`` skips logs whose outputs are complete and whose key (a content hash of the
log, of every file read with it, and of the settings) is unchanged.

This stage knows no command: the command line supplies a *runner* (a picklable callable
that runs one command on one log inside a work folder) and the command's key figures.
Parts:

- :mod:`~inscomp.batch.inputs`: files, globs, ``@LIST`` files; output names; files beside
  each log by a pattern;
- :mod:`~inscomp.batch.keys`: the content-hash key;
- :mod:`~inscomp.batch.folder`: the output folder (manifest, ledger, lock, atomic moves);
- :mod:`~inscomp.batch.task`: one log on a worker;
- :mod:`~inscomp.batch.run`: the cluster and the loop over results;
- :mod:`~inscomp.batch.summary`: the summary files and the page.

A single long log stays one serial task: the filters carry their state from sample to
sample, so a record is never cut; logs are split only by separate records (files).
"""

from inscomp.batch.folder import BatchFolder
from inscomp.batch.inputs import LIST_PREFIX, expand_inputs, find_beside, output_names
from inscomp.batch.keys import file_sha256, settings_digest, task_key
from inscomp.batch.run import cores, dask_client, run_batch
from inscomp.batch.summary import Figure
from inscomp.batch.task import Task, execute

__all__ = ["BatchFolder", "Figure", "LIST_PREFIX", "Task", "cores", "dask_client", "execute",
           "expand_inputs", "file_sha256", "find_beside", "output_names", "run_batch",
           "settings_digest", "task_key"]
