target_sources(rtw PRIVATE arch.cpp network.cpp model.cpp train.cpp train_options.cpp infer.cpp conv_avx2.cpp)
