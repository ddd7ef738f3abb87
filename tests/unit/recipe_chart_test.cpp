// The quality chart draws what the results hold: each recipe's interval in its colour, the floor's
// band, and an error naming a recipe without the row asked for.
#include <gtest/gtest.h>

#include "framework/core/error.h"
#include "framework/core/json.h"
#include "framework/eval/recipe_chart.h"

namespace effort {
namespace {

Json result(double fid_mean, double fid_half) {
  Json row = {{"name", "generated"},
              {"training_seeds", 3},
              {"fid", {{"mean", fid_mean}, {"half", fid_half}, {"sd", fid_half / 2}, {"n", 3}}}};
  Json floor_row = {{"name", "floor"}, {"fid", {{"mean", 0.2}, {"half", 0.01}, {"sd", 0.05}, {"n", 20}}}};
  return {{"rows", Json::array({row})}, {"floor", {{"row", floor_row}}}};
}

int count_colour(const Canvas& c, Rgb want, int x0, int x1) {
  int n = 0;
  for (int y = 0; y < c.height(); ++y)
    for (int x = x0; x < x1; ++x) {
      const Rgb p = c.at(x, y);
      n += p.r == want.r && p.g == want.g && p.b == want.b;
    }
  return n;
}

TEST(RecipeChart, DrawsEachRecipeAndTheFloorBand) {
  const Json a = result(0.3, 0.1), b = result(0.5, 0.05);
  const Canvas c = recipe_chart({{"A", &a}, {"B", &b}}, "generated", {"fid"});
  // The first panel: both recipes' colours (blue, red) and the floor's grey band are drawn.
  EXPECT_GT(count_colour(c, {31, 119, 180}, 150, 460), 40);
  EXPECT_GT(count_colour(c, {214, 39, 40}, 150, 460), 40);
  EXPECT_GT(count_colour(c, {225, 225, 225}, 150, 460), 200);
  // A's interval (0.2 .. 0.4) is wider than B's (0.45 .. 0.55): more of A's colour on its line.
  EXPECT_GT(count_colour(c, {31, 119, 180}, 150, 460), count_colour(c, {214, 39, 40}, 150, 460));
  EXPECT_THROW(recipe_chart({{"A", &a}}, "no such row", {"fid"}), Error);
  EXPECT_THROW(recipe_chart({}, "generated", {"fid"}), Error);
}

}  // namespace
}  // namespace effort
