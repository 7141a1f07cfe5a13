// The state flags above the collision counter (records.h): the counter wraps within its bits and
// never carries into a flag.
#include "test_util.h"

using namespace granvib::edmd;
using granvib::edmd::test::make_particle;
using granvib::edmd::test::quiet_scene;

TEST(Flags, CounterWrapsWithoutTouchingTheFlags)
{
  static_assert(kCountMask == (1u << 29) - 1u, "29 counter bits");
  static_assert((kStateFlags & (kSlideBit | kRideBit | kTailBit)) ==
                    (kSlideBit | kRideBit | kTailBit),
                "every flag above the counter");
  Particle a = make_particle(0, 0, 1, 0, 0, 0);
  a.count = kCountMask;    // 2^29 - 1 collisions
  bump(a);
  EXPECT_EQ(a.count, 0u);
  EXPECT_FALSE(in_tail(a) || sliding(a) || riding(a));
  a.count = kCountMask | kSlideBit | kRideBit | kTailBit;
  bump(a);
  EXPECT_EQ(a.count, kSlideBit | kRideBit | kTailBit);
  a.count = 41u | kRideBit;
  bump(a);
  EXPECT_EQ(collisions_of(a), 42u);
  EXPECT_TRUE(riding(a));
  EXPECT_FALSE(sliding(a) || in_tail(a));

  // through the collisions' bookkeeping (CollisionRules::note)
  CollisionRules rules;
  rules.setup(quiet_scene());
  a.count = kCountMask;
  rules.note(a, 0, 1.0, kPair);
  EXPECT_EQ(a.count, 0u);
  EXPECT_FALSE(in_tail(a));
}

// an engine whose particle has 2^29 - 1 collisions: its next collision leaves it free (with the
// counter carrying into the tail flag it would be taken for a particle in a tail)
TEST(Flags, EngineCollisionAtTheCounterWrap)
{
  Scene s = quiet_scene();
  std::vector<Particle> init = {make_particle(-1.0, 0, 2.0, 1.0, 0, 0),
                                make_particle(1.0, 0, 2.0, -1.0, 0, 0)};
  init[0].count = kCountMask;
  init[1].count = kCountMask - 1u;
  Engine e(s, init);
  int pairs = 0;
  e.hooks.on_collision_ctx = &pairs;
  e.hooks.on_collision = [](void *c, int type, int, int, double) {
    if (type == kPair) ++*static_cast<int *>(c);
  };
  for (int k = 0; k < 100 && pairs == 0; ++k) e.run_events(1);
  ASSERT_EQ(pairs, 1);
  EXPECT_EQ(collisions_of(e.particles()[0]), 0u);
  EXPECT_EQ(collisions_of(e.particles()[1]), kCountMask);
  for (const Particle &p : e.particles()) EXPECT_FALSE(in_tail(p) || sliding(p) || riding(p));
  EXPECT_EQ(e.tails_now(), 0);
  EXPECT_EQ(e.sliding_now(), 0);
  EXPECT_EQ(e.riding_now(), 0);
}
