// example.h — what OLDEX learns from: labelled examples whose attributes are named, so that
// the attribute set can change from one iteration to the next (a robot loses or gains a joint).
//
//   Example e{"waving", {{"theta2_01", 12.5}, {"theta3_01", 90.0}}};
//
// Attribute names of the form `<source>_<digits>` belong to source `<source>` at that frame
// (theta3_07 is joint theta3, frame 7); any other name is a source of its own with one frame.
// A source is what a configuration is made of: a joint, a sensor, a column of a stream.
#pragma once

#include <map>
#include <string>
#include <variant>
#include <vector>

#include "common/behavior/joint_sequence.h"
#include "common/util/flat_map.h"

namespace oldex::context {

// A value is a number (angles, measurements) or a symbol (STAGGER's "red").
using Value = std::variant<double, std::string>;

struct Example {
  std::string label;
  // Absent or NaN = missing.  A flat map: an example is made for every sequence and has a few
  // dozen attributes; a std::map spent an allocation and a tree node on each.
  util::FlatMap<std::string, Value> values;
};

// An attribute's source and frame (behavior::PlaceOf, the naming rule's other direction).
using behavior::AttributePlace;
using behavior::PlaceOf;

// Frames lists, per source, its attribute names ordered by frame, ties by name
// (Delimiter::frames() holds every attribute the delimiter has observed).
using Frames = std::map<std::string, std::vector<std::string>>;

// Compensate fills a missing numeric frame value that lies between two present frames of the
// same source by linear interpolation in the frame number (paper §5.1, Algorithm 4 step 3a).
// A source with no present value in the example stays missing: compensation never invents a
// lost limb.  Frames before the first or after the last present one stay missing too.
void Compensate(Example& e, const Frames& frames);

}  // namespace oldex::context
