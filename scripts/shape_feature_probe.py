#!/usr/bin/python3
# Issue 18 probe: how much of the stature handcrafted features of single synthesized clips carry
# (ridge regression on log stature; docs/shape.md). W = a scripts/train_models.sh work folder.
#   scripts/shape_feature_probe.py [W]  (default ~/.cache/psp/train-v2)
import numpy as np, glob, sys
def feats(f):
    d=np.load(f)
    a=d['tgt_imu_acc'].astype(np.float64); w=d['tgt_imu_gyro'].astype(np.float64)
    h=float(d['tgt_height'][0])
    an=np.linalg.norm(a,axis=2); wn=np.linalg.norm(w,axis=2)
    rel=np.linalg.norm(a[:,:5]-a[:,5:6],axis=2)
    if np.percentile(wn,90,axis=0).max()<0.5: return None
    F=[]
    for x in (an,wn,rel):
        F+=list(np.log(np.sqrt((x**2).mean(0))+1e-3)); F+=list(np.log(np.percentile(x,90,axis=0)+1e-3))
    # lever arms: slope of |a| against |w|^2 (centripetal a = w^2 r) and against |dw/dt| (tangential)
    wd=np.linalg.norm(np.gradient(w,1/60,axis=0),axis=2)
    for i in range(6):
        x=wn[:,i]**2; F.append(np.log(max((x*an[:,i]).sum()/((x*x).sum()+1e-9),1e-4)))
        x=wd[:,i]; F.append(np.log(max((x*an[:,i]).sum()/((x*x).sum()+1e-9),1e-4)))
    for i in range(5):
        x=wn[:,i]**2; F.append(np.log(max((x*rel[:,i]).sum()/((x*x).sum()+1e-9),1e-4)))
    # dominant frequency of pelvis vertical acc (gait cadence)
    v=a[:,5,1]-a[:,5,1].mean(); sp=np.abs(np.fft.rfft(v*np.hanning(len(v)))); fr=np.fft.rfftfreq(len(v),1/60)
    m=(fr>0.5)&(fr<4); F.append(np.log(fr[m][np.argmax(sp[m])]) if m.sum() else 0)
    return np.array(F), h
def load(pat, n):
    fs=sorted(glob.glob(pat)); rng=np.random.default_rng(0); rng.shuffle(fs)
    X=[];Y=[]
    for f in fs[:n]:
        r=feats(f)
        if r is not None: X.append(r[0]); Y.append(r[1])
    return np.array(X), np.array(Y)
import os
W=(sys.argv[1] if len(sys.argv) > 1 else os.path.expanduser('~/.cache/psp/train-v2')) + '/'
X1,Y1=load(W+'ra_real/train/*.npz',700); X2,Y2=load(W+'ra_paper/train/*.npz',700)
X=np.vstack([X1,X2]); Y=np.concatenate([Y1,Y2])
mu=X.mean(0); sd=X.std(0)+1e-9
Xs=np.hstack([(X-mu)/sd, np.ones((len(X),1))])
lam=1.0
beta=np.linalg.solve(Xs.T@Xs+lam*np.eye(Xs.shape[1]), Xs.T@np.log(Y))
print('train clips',len(Y),'train MAE cm %.1f'%(100*np.abs(np.exp(Xs@beta)-Y).mean()))
for v in ['val_child_real','val_child_paper','val_adult']:
    Xv,Yv=load(W+v+'/val/*.npz',200)
    p=np.exp(np.hstack([(Xv-mu)/sd,np.ones((len(Xv),1))])@beta)
    print(v,len(Yv),'MAE cm %.1f'%(100*np.abs(p-Yv).mean()),'prior-mean MAE %.1f'%(100*np.abs(Y.mean()-Yv).mean()))
