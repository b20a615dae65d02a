// disc eval: the paper's evaluation protocols -- confusion matrices and the mAcc / mIoU / fmIoU
// of the ConceptGraphs and HOV-SG protocols, nearest-neighbour association of point clouds, the
// exact Hungarian assignment, and HOV-SG's object retrieval (Acc@k, AUC_top-k).
#pragma once

#include <disc/eval/association.hpp>
#include <disc/eval/confusion.hpp>
#include <disc/eval/hungarian.hpp>
#include <disc/eval/object_overlap.hpp>
#include <disc/eval/retrieval.hpp>
#include <disc/eval/semseg_metrics.hpp>
