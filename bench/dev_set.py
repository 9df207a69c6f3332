"""The development set's seeds, shared by every benchmark that chooses a default.

Procedural catalogue objects at these seeds appear in no test and in no benchmark's test
table (tests use seeds 101-103 and 201-203, the segmentation tables 0-2), so a choice made
on them looks at no object it is later scored on.
"""

DEV_SEEDS = (301, 302, 303)
# A second development set, for choices the first one cannot tell apart (the segmentation
# boundary thresholds): no test or benchmark table uses these seeds either.
SECOND_DEV_SEEDS = (304, 305, 306)
