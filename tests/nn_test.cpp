// The recurrent block: it learns, streams exactly like whole sequences, and survives save / load.
#include "nn/rnn.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace psp::nn {
namespace {

// a short synthetic clip: y is a delayed, mixed copy of x (needs memory, so the LSTM matters)
Sequence toy(int frames, int in, int out, int seed) {
  Sequence s;
  s.frames = frames;
  for (int t = 0; t < frames; ++t) {
    for (int k = 0; k < in; ++k) s.x.push_back(float(std::sin(0.1 * t * (k + 1) + seed)));
    for (int k = 0; k < out; ++k) s.y.push_back(0.5f * s.x[size_t(std::max(t - 2, 0) * in + k % in)]);
  }
  return s;
}

TEST(Rnn, TinyNetworkOverfitsAShortClip) {
  RnnConfig c;
  c.in = 4;
  c.out = 3;
  c.hidden = 32;
  c.layers = 1;
  c.dropout = 0;
  Rnn net(c, 3);
  const std::vector<Sequence> data = {toy(60, 4, 3, 0), toy(60, 4, 3, 1)};
  TrainParams p;
  p.epochs = 400;
  p.batch = 2;
  p.window = 60;
  p.lr = 1e-2;
  const TrainSummary s = net.train(data, p);
  EXPECT_LT(s.last_loss, s.first_loss / 100) << s.brief();
}

TEST(Rnn, StreamingEqualsWholeSequence) {
  RnnConfig c;
  c.in = 5;
  c.out = 2;
  c.hidden = 16;
  c.layers = 2;
  Rnn net(c, 4);
  const Sequence s = toy(50, 5, 2, 2);
  const std::vector<float> whole = net.run(s.x, s.frames);
  RnnStream st;
  float y[2];
  double worst = 0;
  for (int t = 0; t < s.frames; ++t) {
    net.step(st, s.x.data() + size_t(t) * 5, y);
    for (int k = 0; k < 2; ++k) worst = std::max(worst, double(std::abs(y[k] - whole[size_t(t) * 2 + size_t(k)])));
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(Rnn, SaveLoadGivesIdenticalOutputs) {
  RnnConfig c;
  c.in = 3;
  c.out = 3;
  c.hidden = 8;
  Rnn a(c, 5), b(c, 6);
  const Sequence s = toy(20, 3, 3, 3);
  const std::string path = ::testing::TempDir() + "/rnn.pt";
  a.save(path);
  EXPECT_NE(a.run(s.x, s.frames), b.run(s.x, s.frames));
  b.load(path);
  EXPECT_EQ(a.run(s.x, s.frames), b.run(s.x, s.frames));
  RnnConfig other = c;
  other.hidden = 9;
  Rnn wrong(other);
  EXPECT_THROW(wrong.load(path), Error);
  EXPECT_THROW(b.load("/nonexistent/rnn.pt"), Error);
}

TEST(Rnn, ResumedTrainingEqualsUninterruptedTraining) {
  RnnConfig c;
  c.in = 4;
  c.out = 2;
  c.hidden = 12;
  c.dropout = 0.1;  // the dropout masks come from torch's generator: it must be restored too
  const std::vector<Sequence> data = {toy(40, 4, 2, 0), toy(40, 4, 2, 1), toy(40, 4, 2, 2)};
  TrainParams p;
  p.epochs = 6;
  p.batch = 2;
  p.window = 30;
  p.input_noise = 0.01;
  p.progress = false;
  Rnn straight(c, 7);
  straight.train(data, p);
  Rnn part(c, 7);
  p.checkpoint = ::testing::TempDir() + "/ckpt.pt";
  std::remove(p.checkpoint.c_str());
  p.epochs = 3;
  part.train(data, p);  // stopped after 3 epochs
  Rnn resumed(c, 99);   // other initial weights: everything must come from the checkpoint
  p.epochs = 6;
  p.resume = true;
  const TrainSummary s = resumed.train(data, p);
  EXPECT_EQ(s.first_epoch, 3);
  EXPECT_EQ(straight.run(data[0].x, 40), resumed.run(data[0].x, 40));
}

}  // namespace
}  // namespace psp::nn
