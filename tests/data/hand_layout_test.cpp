#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/data/hand_layout.h"

using namespace handretarget;

TEST_CASE("hand layout names joints, fingers and angle columns", "[data][layout]") {
  const HandLayout five = HandLayout::five_fingers();
  CHECK(five.letters() == "TIMRP");
  CHECK(five.n_fingers() == 5);
  CHECK(five.n_joints() == 15);
  CHECK(five.n_angles() == 45);
  CHECK(five.angle_column(0) == "Joint1Tx");
  CHECK(five.angle_column(13) == "Joint2Iy");
  CHECK(five.angle_column(44) == "Joint3Pz");
  CHECK(five.joint_name(0) == "Thumb01");
  CHECK(five.joint_name(4) == "Index02");
  CHECK(five.joint_name(14) == "Pinky03");
  CHECK(five.finger_name(0) == "thumb");
  CHECK(five.finger_name(4) == "pinky");
  CHECK(five.finger_of_angle(26) == 2);
  CHECK(five.angle_columns().size() == 45);
  CHECK(five.joint_names().size() == 15);

  const HandLayout tm = HandLayout::from_letters("TM");
  CHECK(tm.angle_column(9) == "Joint1Mx");
  CHECK(tm.joint_name(3) == "Middle01");
  CHECK(tm.finger_name(1) == "middle");
  CHECK_THROWS_AS(tm.angle_column(18), ShapeError);
}

TEST_CASE("hand layout rejects letters that are not a subsequence of TIMRP", "[data][layout]") {
  CHECK_THROWS_AS(HandLayout::from_letters(""), ConfigError);
  CHECK_THROWS_AS(HandLayout::from_letters("TIX"), ConfigError);
  CHECK_THROWS_AS(HandLayout::from_letters("IT"), ConfigError);
  CHECK_THROWS_AS(HandLayout::from_letters("TT"), ConfigError);
  CHECK_THROWS_AS(HandLayout::from_letters("tim"), ConfigError);
  CHECK_THROWS_WITH(HandLayout::from_letters("TIX"), Catch::Contains("'X'") && Catch::Contains("TIMRP"));
}

TEST_CASE("hand layout JSON round trip", "[data][layout]") {
  for (const char* letters : {"TIM", "TIMRP", "IP", "T"}) {
    const HandLayout l = HandLayout::from_letters(letters);
    const HandLayout back = HandLayout::from_json(nlohmann::json::parse(l.to_json().dump()));
    CHECK(back == l);
  }
  CHECK(HandLayout::from_json({{"letters", "TIM"}}).n_angles() == 27);
  CHECK_THROWS_WITH(HandLayout::from_json({{"letters", "TIM"}, {"n_angles", 45}}), Catch::Contains("n_angles"));
  CHECK_THROWS_WITH(HandLayout::from_json({{"fingers", "TIM"}}), Catch::Contains("letters"));
  CHECK_THROWS_WITH(HandLayout::from_json({{"letters", "TIM"}, {"extra", 1}}), Catch::Contains("extra"));
  CHECK_THROWS_AS(HandLayout::from_json({{"letters", 3}}), ConfigError);
}
