# The cluster recipes of docs/bench.md and README.md run for real (tests/cluster/cluster_test.py):
# a single-node Slurm the test starts (munge, slurmctld, slurmd) and GNU parallel each run the
# docs' job array over `bench --quick`, with one shard interrupted and resumed, and their merge is
# compared with one uninterrupted run (the fixture pipe_cluster_reference); pipe_cluster_docs checks
# the README's copies and the Kubernetes manifest. Debian's python3 with python3-yaml; slurm-wlm,
# slurmctld, slurmd, munge and parallel are in scripts/setup.sh. The two scheduler tests take turns
# (both load the 2 cores), and the fixture runs first.
set(SHADEDIFF_CLUSTER_DIR ${CMAKE_CURRENT_BINARY_DIR}/cluster)
set(SHADEDIFF_CLUSTER_ARGS --shadediff $<TARGET_FILE:shadediff> --source ${PROJECT_SOURCE_DIR}
    --reference ${SHADEDIFF_CLUSTER_DIR}/reference)
foreach(what reference docs slurm parallel)
  add_test(NAME pipe_cluster_${what}
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cluster/cluster_test.py ${what}
            ${SHADEDIFF_CLUSTER_ARGS} --workdir ${SHADEDIFF_CLUSTER_DIR}/${what})
  set_tests_properties(pipe_cluster_${what} PROPERTIES LABELS pipe TIMEOUT 240)
endforeach()
set_tests_properties(pipe_cluster_reference PROPERTIES FIXTURES_SETUP pipe_cluster_reference)
set_tests_properties(pipe_cluster_slurm pipe_cluster_parallel PROPERTIES
  FIXTURES_REQUIRED pipe_cluster_reference RESOURCE_LOCK shadediff_cluster)
