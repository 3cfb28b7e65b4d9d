# SPDX-License-Identifier: GPL-3.0-or-later
"""mm_schema.py - the checkpoint's names for figures.py, mirrored from
common/schema.h and the column tables of common/record.c.

Generated: tests/test_record.c (test_record_python_mirror_agrees) fails when
this file and the C names disagree and writes the file they imply to
build/tests/mm_schema.py; copy that here rather than editing by hand.
"""
FORMAT = "metamorph-checkpoint"
FORMAT_VERSION = 3
ATTR_FORMAT = "format"
ATTR_FORMAT_VERSION = "format_version"
ATTR_CONFIG_HASH = "config_hash"
ATTR_CONFIG_TEXT = "config_text"
ATTR_CONFIG_RESOLVED = "config_resolved"
ATTR_GIT_REV = "git_rev"
ATTR_GENERATION = "generation"
ATTR_SCENARIO = "scenario"
ATTR_STAGES = "stages"
GROUP_NEAT = "neat"
GROUP_POPULATION = "population"
GROUP_CHAMPION = "champion"
GROUP_HISTORY = "history"
GROUP_HISTORY_CHAMPION = "history/champion"
GROUP_HISTORY_PARETO = "history/pareto"
PARETO_GENERATION = "pareto/generation"
PARETO_STAGE_DISTANCE = "pareto/stage_distance"
GROUP_NOVELTY = "novelty"
NOVELTY_BEHAVIOUR = "behaviour"
HISTORY_GENERATION = "generation"
GENOME_TABLES = (
    "node_offset",
    "conn_offset",
    "genome_id",
    "node_id",
    "node_kind",
    "node_act",
    "conn_innov",
    "conn_in",
    "conn_out",
    "conn_weight",
    "conn_enabled",
)
# 1-D datasets: one value per genome (/population) or generation (/history)
RESULT_COLUMNS = (
    "flags",
    "cells_larva",
    "cells_adult",
    "cells_added",
    "cells_removed",
    "cells_created",
    "fitness",
    "d1",
    "d2",
    "size_ratio",
)
HISTORY_COLUMNS = (
    "generation",
    "n_species",
    "best_cells_larva",
    "best_cells_adult",
    "best_cells_added",
    "best_cells_removed",
    "best_cells_created",
    "best_fitness",
    "mean_fitness",
    "best_d1",
    "best_d2",
    "best_size_ratio",
    "mean_cells_added",
    "mean_cells_removed",
    "mean_size_ratio",
    "champion_quarter_d1",
    "champion_quarter_d2",
    "champion_step_error_d1",
    "champion_step_error_d2",
)
# 2-D datasets: rows x stages (the root attribute stages names them)
RESULT_STAGE_COLUMNS = (
    "stage_distance",
    "stage_cells",
    "stage_added",
    "stage_removed",
    "stage_flags",
)
HISTORY_STAGE_COLUMNS = (
    "best_stage_distance",
    "best_stage_cells",
    "best_stage_added",
    "best_stage_removed",
    "mean_stage_added",
    "mean_stage_removed",
    "champion_quarter_stage_distance",
    "champion_step_error_stage",
)
