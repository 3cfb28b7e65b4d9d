# SPDX-License-Identifier: GPL-3.0-or-later
# Sourced by make run, tests and Slurm scripts: lets Open MPI 4.1 start as
# root, with more ranks than cores, with no ssh client and in containers
# without ptrace. Values already set by the user win. What each one does:
#   OMPI_ALLOW_RUN_AS_ROOT(_CONFIRM)  mpirun refuses root without both
#   rmaps_base_oversubscribe=1        more ranks than cores ("not enough slots")
#   plm=isolated                      one node: no ssh/rsh launcher needed
#   btl_vader_single_copy_mechanism   none: CMA needs ptrace, which containers forbid
#   mpi_yield_when_idle=1             a waiting rank yields its core
#   HDF5_USE_FILE_LOCKING=FALSE       file systems without flock (NFS, some containers)
# tools/mpirun is mpirun with these set.
export OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1}
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}
export OMPI_MCA_rmaps_base_oversubscribe=${OMPI_MCA_rmaps_base_oversubscribe:-1}
export OMPI_MCA_plm=${OMPI_MCA_plm:-isolated}
export OMPI_MCA_btl_vader_single_copy_mechanism=${OMPI_MCA_btl_vader_single_copy_mechanism:-none}
export OMPI_MCA_mpi_yield_when_idle=${OMPI_MCA_mpi_yield_when_idle:-1}
export HDF5_USE_FILE_LOCKING=${HDF5_USE_FILE_LOCKING:-FALSE}
